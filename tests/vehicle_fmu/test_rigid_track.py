"""The vehicle on a rigid track with the contact step solver (S1002/UIC60): static wheel loads,
quasi-static curving, impact without bounce, kinematic hunting wavelength (Klingel)."""
import dataclasses
import math

import numpy as np
import pytest

from vehicle_fmu.kinematics import GRAVITY
from vehicle_fmu.model import VehicleSimulator
from vehicle_fmu.multibody import CARBODY, WHEELSET_BODIES, dof


def _sim(params, geometry, **kw):
    return VehicleSimulator(params, geometry=geometry, **kw)


def test_static_equilibrium_straight(crh380a, geometry_043):
    """Straight track, at rest in the design position: after 0.3 s each wheel carries 1/8 of the
    weight within 0.5 % (measured 0.02 %); spring forces = hand weight shares within 0.5 %."""
    sim = _sim(crh380a, geometry_043, curve_radius=0.0)
    for _ in range(300):
        sim.do_step(1e-3)
    W = crh380a.total_mass * GRAVITY
    np.testing.assert_allclose(sim.state.wheels.normal_force, W / 8, rtol=0.005)
    assert np.all(sim.state.wheels.state == 1)
    forces = sim.model.suspension_forces(sim.state.q, sim.state.v)
    for el, f in zip(sim.model.elements, forces):
        share = (crh380a.carbody.mass / 4 if el.kind == "secondary"
                 else crh380a.carbody.mass / 8 + crh380a.bogie.mass / 4) * GRAVITY
        assert -f[2] == pytest.approx(share, rel=0.005), el.name
    assert abs(sim.state.q[dof(CARBODY, "z")]) < 1e-4


def _quasi_static_lateral(params, geometry, speed, radius, cant, settle=1.2, average=0.3):
    sim = _sim(params, geometry, speed=speed, curve_radius=radius, cant=cant)
    q0, _ = sim.model.quasi_static_support_loads()
    sim.state.q[:] = q0
    n_avg = int(average / 1e-3)
    total = []
    for i in range(int(settle / 1e-3)):
        sim.do_step(1e-3)
        if i >= int(settle / 1e-3) - n_avg:
            total.append(sim.state.wheelset_loads[:, 1].sum())
    return float(np.mean(total)), sim


@pytest.mark.parametrize("speed", [None, 70.0])
def test_curving_with_cant(crh380a, geometry_043, speed):
    """R = 3000 m, cant 0.1 m: at the balance speed the lateral rail forces (sum over the wheelsets)
    vanish (< 1 % of m g h/s; measured 0.1 %); at 70 m/s they equal m (V²/R cos(phi) - g sin(phi))
    within 3 % (measured -0.02 %: 54.69 kN vs 54.70 kN)."""
    R, h = 3000.0, 0.1
    from vehicle_fmu.kinematics import TrackFrames
    V = TrackFrames(1.0, R, h).balance_speed if speed is None else speed
    lateral, sim = _quasi_static_lateral(crh380a, geometry_043, V, R, h)
    m = crh380a.total_mass
    phi = math.asin(h / 1.5)
    expected = m * (V ** 2 / R * math.cos(phi) - GRAVITY * math.sin(phi))
    if speed is None:
        assert abs(lateral) < 0.01 * m * GRAVITY * h / 1.5
    else:
        assert lateral == pytest.approx(expected, rel=0.03)
        assert lateral == pytest.approx(m * (V ** 2 / R - GRAVITY * h / 1.5), rel=0.03)


@pytest.mark.parametrize("restitution", [0.0, 0.5])
def test_lifted_wheelset_impact(crh380a, geometry_043, restitution):
    """Wheelset 1 lifted 3 mm and released on straight track. With e = 0 it lands without bounce (upward
    velocity < 2 mm/s against a 0.65 m/s impact), it is at rest in contact within 20 ms, stays in contact
    and on the rail (the impact is localised by contact.stepping.advance; the persistent contact is held
    at position level). With e = 0.5 it rebounds at e times the impact speed at the localised impact
    time within 1 % (control: the test can fail)."""
    sim = _sim(crh380a, geometry_043, curve_radius=0.0, restitution_coefficient=restitution)
    iz = dof(WHEELSET_BODIES[0], "z")
    sim.state.q[iz] = 0.003
    landed_at, v_impact, t_impact = None, 0.0, None
    vz, states, z = [], [], []
    v_prev = 0.0
    for i in range(150):
        v_before = sim.state.v[iz]
        if landed_at is None:
            a_last, v_prev = (v_before - v_prev) / 1e-3, v_before
        sim.do_step(1e-3)
        if landed_at is None and np.all(sim.state.wheels.state[:2] > 0):
            landed_at, v_impact = i, v_before
            t_impact = min(e.time for e in sim.last_events)     # localised recontact (+-50 us)
        if landed_at is not None:
            vz.append(sim.state.v[iz])
            states.append(sim.state.wheels.state[:2].copy())
            z.append(sim.state.q[iz])
    # fall time by hand: a = (primary preload + 2 kz d + m g)/m ~ 78 m/s² (the spring relaxes by at
    # most 3 mm of 54 mm static deflection, so a is nearly constant): t = sqrt(2 d / a) ~ 8.8 ms
    p = crh380a
    preload = 2 * (p.carbody.mass / 8 + p.bogie.mass / 4) * GRAVITY
    a = (preload + 2 * p.primary.kz * 0.003 + p.wheelset.mass * GRAVITY) / p.wheelset.mass
    t_fall = math.sqrt(2 * 0.003 / a)
    assert landed_at is not None and abs((landed_at + 1) * 1e-3 - t_fall) <= 2e-3
    vz, states, z = np.array(vz), np.array(states), np.array(z)
    if restitution == 0.0:
        # no bounce: the only upward motion is the geometric removal of the few-um penetration of the
        # localised impact step (measured 1.0 mm/s once, against the 0.65 m/s impact)
        assert np.max(vz) < 2e-3
        # the geometric correction leaves a decaying alternation of the normal velocity (measured
        # 2e-4 m/s after 20 ms, 1e-12 after 100 ms)
        assert np.all(np.abs(vz[20:]) < 1e-3) and np.all(np.abs(vz[100:]) < 1e-9) and np.all(states > 0)
        # back on the rail (within 1 um from 20 ms on, to 1e-9 m at the end)
        assert np.max(np.abs(z[20:] - z[-1])) < 1e-6 and abs(z[-1]) < 1e-9
    else:
        # Newton's law at the localised impact time: the approach velocity extrapolated from the last
        # free step to the impact (v_imp = v_before + a (t_imp - t_step)), reversed times e, then
        # decelerated again for the rest of the step; within 1 % (measured 0.2 %)
        t_step = landed_at * 1e-3
        v_imp = v_impact + a_last * (t_impact - t_step)
        expected = -restitution * v_imp + a_last * (t_step + 1e-3 - t_impact)
        assert vz[0] == pytest.approx(expected, rel=0.01)
        assert vz[0] > restitution * -v_impact * 1.05          # control: faster than e v at the step start


def _cone_on_crown_geometry(r0):
    """Conical wheel (1:20) on a circular-crown (R 300 mm) rail without inclination: an almost linear
    rolling-radius difference, so that the kinematic (Klingel) oscillation is a clean harmonic."""
    from contact.geometry import WheelsetGeometry
    from contact.profiles import Profile
    y = np.linspace(-0.06, 0.06, 241)
    wheel = Profile(y, y / 20.0, "wheel", name="cone 1:20")
    R, a, slope = 0.30, 0.030, 20.0
    yc = np.linspace(-a, a, 601)
    z_a = -R + math.sqrt(R ** 2 - a ** 2)
    side = np.linspace(a, a + 0.030 / slope, 61)[1:]
    ys = np.r_[-side[::-1], yc, side]
    zs = np.r_[z_a - slope * (side[::-1] - a), -R + np.sqrt(R ** 2 - yc ** 2), z_a - slope * (side - a)]
    return WheelsetGeometry(wheel, Profile(ys, zs, "rail", name="crown R300"), rail_inclination=0.0,
                            nominal_radius_m=r0)


def test_kinematic_hunting_wavelength_klingel(crh380a):
    """Free wheelsets (primary kx = ky = 1 N/m: no yaw or lateral restraint) at 5 m/s, wheelset 1
    released 3 mm off centre: the wavelength of its lateral oscillation (from the zero crossings) matches
    Klingel's lambda = 2 pi sqrt(r0 e / lambda_eq) with the contact library's equivalent conicity
    (EN 15302, 3 mm) and the centred e, r0, within 3 % (measured +1.3 %: 15.61 m vs 15.41 m; creep
    compliance and inertia lengthen it slightly).
    (With S1002/UIC60 1:40 the conicity depends strongly on the amplitude -- 0.36 at 1 mm, 0.18 at
    3 mm -- and the large gravitational stiffness damps the free wheelset within a cycle, so the
    wavelength is not one number; the cone isolates the vehicle/contact coupling.)"""
    geometry = _cone_on_crown_geometry(crh380a.nominal_rolling_radius)
    soft = dataclasses.replace(crh380a, primary=dataclasses.replace(crh380a.primary, kx=1.0, ky=1.0, cx=0.0, cy=0.0))
    V = 5.0
    sim = _sim(soft, geometry, speed=V, curve_radius=0.0)
    iy = dof(WHEELSET_BODIES[0], "y")
    eq = geometry.equilibrium_table(np.array([0.003]))          # released on its rails
    sim.state.q[iy] = 0.003
    sim.state.q[dof(WHEELSET_BODIES[0], "roll")] = eq.roll_rad[0]
    sim.state.q[dof(WHEELSET_BODIES[0], "z")] = eq.rise_m[0]
    ys = []
    for _ in range(4200):
        sim.do_step(1e-3)
        ys.append(sim.state.q[iy])
    ys = np.array(ys)
    s = V * np.arange(1, len(ys) + 1) * 1e-3
    cross = np.nonzero(np.sign(ys[:-1]) != np.sign(ys[1:]))[0]
    sc = s[cross] - ys[cross] * (s[cross + 1] - s[cross]) / (ys[cross + 1] - ys[cross])
    assert len(sc) >= 3
    wavelength = 2.0 * np.mean(np.diff(sc))
    q = geometry.query(np.zeros(1), np.zeros(1))
    e = 0.5 * (q.wheel_contact_lateral_m[0, 0, 0] - q.wheel_contact_lateral_m[0, 1, 0])
    r0 = q.rolling_radius_m[0, 0, 0]
    conicity = geometry.equivalent_conicity(amplitude_m=0.003)
    klingel = 2 * math.pi * math.sqrt(r0 * e / conicity)
    assert wavelength == pytest.approx(klingel, rel=0.03), (wavelength, klingel)
    # kinematic: hardly damped, and the unrestrained wheelset is weakly unstable (Wickens): measured +0.2 %
    assert 0.9 < 0.5 * (ys.max() - ys.min()) / 0.003 <= 1.02
