"""Lateral bump stops car body - bogie: the force law of the vehicle file and the sway it allows.

Law (vehicle file, ``[lateral_bump_stop]``): F(d) = sign(d) (k1 e + k3 e³), e = max(|d| - play, 0).
Oracles: the law evaluated by hand; the car body's lateral force balance with the bogies held,
m a = 4 ky d + 2 F(d) (springs and stops in the same plane, so one relative deflection d), solved as a
scalar root.
"""
import numpy as np
import pytest

from vehicle_fmu.kinematics import GRAVITY, TrackFrames
from vehicle_fmu.multibody import BOGIE_1, BOGIE_2, CARBODY, N_DOF, VehicleModel, dof


def test_force_law_by_hand(crh380a):
    """Zero within the free play (ends included), k1 e + k3 e³ beyond, odd; the tangent stiffness is
    the law's derivative (central difference, 1e-6) and the inverse law returns the deflection."""
    stop = crh380a.lateral_bump_stop
    c, k1, k3 = stop.free_play, stop.stiffness, stop.cubic_stiffness
    for d in (0.0, 0.3 * c, c, -c, -0.99 * c):
        assert stop.force(d) == 0.0 and stop.tangent_stiffness(d) == 0.0
    for e in (1e-4, 0.005, 0.015, 0.03):
        hand = k1 * e + k3 * e ** 3
        assert stop.force(c + e) == pytest.approx(hand, rel=1e-12)
        assert stop.force(-(c + e)) == -stop.force(c + e)
        fd = (stop.force(c + e + 1e-7) - stop.force(c + e - 1e-7)) / 2e-7
        assert stop.tangent_stiffness(c + e) == pytest.approx(fd, rel=1e-6)
        assert stop.tangent_stiffness(-(c + e)) == stop.tangent_stiffness(c + e)
        assert stop.deflection(hand) == pytest.approx(c + e, rel=1e-12)
    # progressive: the stiffness grows with the compression
    k = [stop.tangent_stiffness(c + e) for e in (0.001, 0.01, 0.02, 0.03)]
    assert all(a < b for a, b in zip(k, k[1:]))


def test_stop_forces_are_an_action_reaction_pair(crh380a):
    """Model level: no force at q = 0 or inside the play; beyond it equal and opposite lateral forces
    on car body and bogie (net zero to round-off), of the law's magnitude, restoring."""
    model = VehicleModel(crh380a, TrackFrames(55.0, 0.0, 0.0))
    stop = crh380a.lateral_bump_stop
    assert not model.bump_stop_forces(np.zeros(N_DOF)).any()
    q = np.zeros(N_DOF)
    q[dof(CARBODY, "y")] = 0.9 * stop.free_play
    assert not model.bump_stop_forces(q).any()
    q[dof(CARBODY, "y")] = -(stop.free_play + 0.012)
    f = model.bump_stop_forces(q)
    F = stop.force(-(stop.free_play + 0.012))
    assert f[dof(CARBODY, "y")] == pytest.approx(-2 * F, rel=1e-12) and f[dof(CARBODY, "y")] > 0
    for b in (BOGIE_1, BOGIE_2):
        assert f[dof(b, "y")] == pytest.approx(F, rel=1e-12)
    assert abs(f[dof(CARBODY, "y")] + f[dof(BOGIE_1, "y")] + f[dof(BOGIE_2, "y")]) < 1e-9 * abs(F)
    # the yaw moments of the two stops on the car body cancel for a pure sway
    assert abs(f[dof(CARBODY, "yaw")]) < 1e-9 * abs(F)


def _carbody_quasi_static(model, extra):
    """Car body alone on its suspension (bogies and wheelsets held at q = 0): Newton on
    K q = f + extra + f_bump(q) over the car-body DOFs."""
    i = np.arange(6 * CARBODY, 6 * CARBODY + 6)
    f = model.f_static + extra
    q = np.zeros(N_DOF)
    for _ in range(50):
        r = (f - model.K @ q + model.bump_stop_forces(q))[i]
        if np.abs(r).max() < 1e-9 * np.abs(f[i]).max():
            return q
        q[i] += np.linalg.solve((model.K + model.bump_stop_stiffness(q))[np.ix_(i, i)], r)
    raise AssertionError("no convergence")


@pytest.mark.parametrize("accel_g", [0.2, 0.5, 1.0])
def test_sway_under_steady_lateral_load_is_limited_by_the_stops(crh380a, accel_g):
    """Steady lateral load m a on the car body (straight track, bogies held): its deflection at the
    stops solves m a = 4 ky d + 2 F(d) (scalar root, 1e-6) and stays below the free play plus the law's
    deflection under the whole load, play + F^-1(m a / 2); without stops it would be m a / (4 ky)
    (0.67 m at 1 g). Measured: 47 / 54 / 61 mm at 0.2 / 0.5 / 1 g (free play 35 mm)."""
    p = crh380a
    model = VehicleModel(p, TrackFrames(55.0, 0.0, 0.0))
    a = accel_g * GRAVITY
    extra = np.zeros(N_DOF)
    extra[dof(CARBODY, "y")] = -p.carbody.mass * a
    q = _carbody_quasi_static(model, extra)
    d = model.bump_stop_deflections(q)
    assert d[0] == pytest.approx(d[1], rel=1e-9) and d[0] < 0
    stop, ky = p.lateral_bump_stop, p.secondary.ky
    load = p.carbody.mass * a
    lo, hi = 0.0, 1.0                                    # m a = 4 ky x + 2 F(x), x = |d|
    for _ in range(200):
        x = 0.5 * (lo + hi)
        lo, hi = (x, hi) if 4 * ky * x + 2 * stop.force(x) < load else (lo, x)
    assert abs(d[0]) == pytest.approx(0.5 * (lo + hi), rel=1e-6)
    assert stop.free_play < abs(d[0]) < stop.deflection(load / 2)
    assert abs(d[0]) < 0.5 * load / (4 * ky)


def test_whole_vehicle_sway_limited_by_the_stops(crh380a):
    """Whole vehicle on rigid rails under a steady 0.5 g lateral ground acceleration (model's
    quasi-static state, bogies free): the stops carry less than the car body's lateral load, so their
    deflection stays below play + F^-1(m_cb a / 2); the wheelsets carry the total m a."""
    p = crh380a
    model = VehicleModel(p, TrackFrames(55.0, 0.0, 0.0))
    a = 0.5 * GRAVITY
    q, loads = model.quasi_static_support_loads(extra_load=model.seismic_forces(0.0, [0.0, a, 0.0]))
    d = model.bump_stop_deflections(q)
    stop = p.lateral_bump_stop
    assert np.all(np.abs(d) > stop.free_play)
    assert np.all(np.abs(d) < stop.deflection(p.carbody.mass * a / 2))
    assert loads[:, 1].sum() == pytest.approx(p.total_mass * a, rel=1e-6)
