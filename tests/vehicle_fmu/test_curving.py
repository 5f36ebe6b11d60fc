"""Steady curving: the wheel-load transfer against the exact moment balance of the whole vehicle.

Oracle (rigid-body statics, independent of the suspension): the rails' vertical loads are the only
forces with a moment about the track centre line at rail level, so per wheelset
ΔP·2b = (P_outer − P_inner)·b and, summed over the wheelsets,

    Σ ΔP·2b = Σ_i [ (h_i + z_i) (−F_iy) + ỹ_i F_iz ] + Σ_i M_ix,

F_i = m_i (g − a_f) the weight and centrifugal load of body i in its canted trajectory frame
(a_f = V²/R horizontal), (ỹ_i, h_i + z_i) its CG relative to the line of its supporting wheelsets
(ỹ_i = y_i − δ_i cos φ, the chord of the wheelsets lies δ_i = R (1 − cos(s/R)) inside the body's
tangent: mean over the car body's four wheelsets, lw²/(2R)-type for a bogie, 0 for a wheelset, with a
vertical part δ_i sin φ on canted track) and M_ix the Euler moments of the frames turning at V/R
(wheelset spin gyroscopic Iyy (V/r0)(V/R) cos φ, −ω_y ω_z (Iz − Iy) of every body). The car body's
sway enters through its weight moment m g ỹ (the old fixed-direction preload pair cancelled it).
"""
import math

import numpy as np
import pytest

from vehicle_fmu.kinematics import GRAVITY, RAIL_SPAN, TrackFrames
from vehicle_fmu.multibody import CARBODY, N_BODIES, WHEELSET_BODIES, VehicleModel


def _transfer_from_loads(model, q, loads):
    """Σ_k ΔP_k·2b: moment of the rails' loads about each wheelset's own track centre line at rail
    level, −(M_x + y F_z − (r0 + z) F_y) with the loads at the wheelset centre (y, z)."""
    r0 = model.params.nominal_rolling_radius
    ws = np.asarray(q).reshape(N_BODIES, 6)[list(WHEELSET_BODIES)]
    L = np.asarray(loads).reshape(len(WHEELSET_BODIES), 6)
    return -(L[:, 3] + ws[:, 1] * L[:, 2] - (r0 + ws[:, 2]) * L[:, 1])


def _moment_balance(p, speed, radius, cant, q):
    """Σ ΔP·2b of the rigid-body statics above for the displaced state q (closed form)."""
    k = 1.0 / radius
    phi = math.asin(cant / RAIL_SPAN)                 # outer (right) rail raised: frame roll -phi
    s, c = -math.sin(phi), math.cos(phi)              # sin, cos of the frame roll
    a = speed ** 2 * k
    g_frame = -GRAVITY * np.array([0.0, s, c])
    a_frame = a * np.array([0.0, c, -s])
    w = speed * k * np.array([0.0, s, c])
    lb, lw, r0 = p.half_bogie_spacing, p.half_wheelbase, p.nominal_rolling_radius
    chord = lambda arc: (1.0 - math.cos(arc * k)) / k                         # noqa: E731
    support = [np.mean([chord(lb + lw), chord(lb - lw)] * 2), chord(lw), chord(lw)] + [0.0] * 4
    heights = [p.carbody_cg_height, p.bogie_cg_height, p.bogie_cg_height] + [r0] * 4
    bodies = [p.carbody, p.bogie, p.bogie] + [p.wheelset] * 4
    Q = np.asarray(q).reshape(N_BODIES, 6)
    total = 0.0
    for i, (body, h, d) in enumerate(zip(bodies, heights, support)):
        F = body.mass * (g_frame - a_frame)
        y_rel, z_rel = Q[i, 1] - d * c, h + Q[i, 2] - d * s
        total += y_rel * F[2] - z_rel * F[1]
        Ix, Iy, Iz = body.inertia
        total += -w[1] * w[2] * (Iz - Iy)
        if i in WHEELSET_BODIES:
            total += Iy * speed / r0 * w[2]
    return total


def test_steady_curving_moment_balance_quasi_static(crh380a):
    """55 m/s, R = 2000 m, no cant (1.51 m/s² unbalanced): the transfer from the quasi-static support
    loads equals the moment balance within 3 % (measured +0.002 %: 124.7 kN m; before the fix of the
    preload pair 30 % below, 103.7 vs 148.9 kN m; without bump stops +0.003 %, 154.8 kN m). The car body rests on its bump stops: sway 40 mm
    (CG, 59 mm from the chord of the wheelsets; 110 mm without stops, 96 mm before the fix), and the
    deflection at the stops (45 mm) is the free play plus the law's deflection under the stop force."""
    V, R = 55.0, 2000.0
    model = VehicleModel(crh380a, TrackFrames(V, R, 0.0))
    q, loads = model.quasi_static_support_loads()
    transfer = _transfer_from_loads(model, q, loads).sum()
    balance = _moment_balance(crh380a, V, R, 0.0, q)
    assert transfer == pytest.approx(balance, rel=0.03)
    # without the sway the balance would be Σ m a h (+ gyroscopic): the sway moment is a real part
    W_cb = crh380a.carbody.mass * GRAVITY
    assert balance - _moment_balance(crh380a, V, R, 0.0, np.zeros_like(q)) > 0.03 * W_cb * 0.75
    stop = crh380a.lateral_bump_stop
    d = model.bump_stop_deflections(q)
    assert np.all(np.abs(d) > stop.free_play)
    F = np.array([stop.force(x) for x in d])
    np.testing.assert_allclose(np.abs(d), [stop.deflection(f) for f in F], rtol=1e-9)


@pytest.mark.parametrize("radius, cant", [(2000.0, None), (3000.0, 0.1), (3000.0, 0.15)])
def test_balance_speed_keeps_left_and_right_loads_equal(crh380a, radius, cant):
    """At the balance speed (V²/R = g tan φ; for R = 2000 m the cant that balances 55 m/s, 0.229 m) the
    left and right wheel loads of every wheelset are equal within 2 % of the static wheel load
    (measured < 0.6 %: the wheelsets' gyroscopic moment and the chord offsets of the supports), and the
    transfer matches the moment balance within 0.2 % of P̄·2b. The car body sits on the chord of its
    wheelsets (q_y = (lb² + lw²)/(2R) cos φ inwards, within 1 %), so its weight has no moment about the
    supports."""
    if cant is None:
        cant = RAIL_SPAN * math.sin(math.atan(55.0 ** 2 / (GRAVITY * radius)))
    V = TrackFrames(1.0, radius, cant).balance_speed
    model = VehicleModel(crh380a, TrackFrames(V, radius, cant))
    q, loads = model.quasi_static_support_loads()
    transfer = _transfer_from_loads(model, q, loads)
    P_static = loads[:, 2] / 2.0
    b = RAIL_SPAN / 2.0
    assert np.max(np.abs(transfer / (2 * b) / P_static)) < 0.02
    P_ref = crh380a.total_mass * GRAVITY / 8
    assert abs(transfer.sum() - _moment_balance(crh380a, V, radius, cant, q)) < 0.002 * P_ref * 2 * b
    lb, lw = crh380a.half_bogie_spacing, crh380a.half_wheelbase
    chord = ((lb + lw) ** 2 + (lb - lw) ** 2) / (4 * radius)
    assert q[6 * CARBODY + 1] == pytest.approx(chord * math.cos(math.asin(cant / RAIL_SPAN)), rel=0.01)


def test_steady_curving_moment_balance_rigid_track_simulation(crh380a):
    """The same case simulated on the rigid track (S1002/UIC60, contact solver), from the quasi-static
    state: after 0.5 s the time mean of the transfer from the contact loads over 3 s equals the moment
    balance of the mean state within 3 % (the inertia terms average out over the window). The bogies
    run a ~1.9 Hz lateral limit cycle at this cant deficiency (wheelsets 0 to -6 mm), which the car body
    on its stops follows, so only the mean is steady. Measured: +0.03 % (125.9 kN m; quasi-static
    124.7 kN m), mean sway 42 mm, 45 mm at the stops."""
    from vehicle_fmu.model import VehicleSimulator
    V, R = 55.0, 2000.0
    sim = VehicleSimulator(crh380a, speed=V, curve_radius=R, cant=0.0, contact_mode=0)
    model = sim.model
    transient, window, h = 0.5, 3.0, 1e-3
    for _ in range(int(round(transient / h))):
        sim.do_step(h)
    transfers, states = [], []
    for _ in range(int(round(window / h))):
        sim.do_step(h)
        transfers.append(_transfer_from_loads(model, sim.state.q, sim.state.wheelset_loads).sum())
        states.append(sim.state.q.copy())
    q_mean = np.mean(states, axis=0)
    assert np.mean(transfers) == pytest.approx(_moment_balance(crh380a, V, R, 0.0, q_mean), rel=0.03)
    assert np.all(np.abs(model.bump_stop_deflections(q_mean)) > crh380a.lateral_bump_stop.free_play)
