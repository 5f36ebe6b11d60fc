"""Time stepping without the contact solver (coupled mode, loads given): equilibrium, exactness of the
mobility relation, accuracy against the matrix-exponential solution, bit-identical replay."""
import numpy as np
import pytest
import scipy.linalg

from vehicle_fmu.model import COUPLED, VehicleSimulator
from vehicle_fmu.multibody import CARBODY, N_DOF, dof


def _coupled(crh380a, **kw):
    return VehicleSimulator(crh380a, contact_mode=COUPLED, **kw)


def test_static_loads_keep_equilibrium(crh380a):
    """Straight track, wheelsets loaded with the static rail loads: the vehicle stays at q = 0 (1e-12 m)."""
    sim = _coupled(crh380a, curve_radius=0.0)
    _, loads = sim.model.quasi_static_support_loads()
    for _ in range(200):
        sim.do_step(1e-3, loads)
    assert np.max(np.abs(sim.state.q)) < 1e-12


@pytest.mark.parametrize("step, n_sub", [(1e-3, 1), (2.5e-3, 3)])
def test_mobility_relation_exact(crh380a, step, n_sub):
    """v_end = v_free + Y f for the communication step (also across internal sub-steps), to 1e-9."""
    sim = _coupled(crh380a, coupling_step=step, curve_radius=5000.0, cant=0.1)
    rng = np.random.default_rng(1)
    sim.state.v[:] = rng.normal(scale=0.01, size=N_DOF)
    sim.state.q[:] = rng.normal(scale=0.001, size=N_DOF)
    sim.state.ground_acc[:] = (0.3, 1.5, -0.7)
    assert sim.substeps(step)[0] == n_sub
    v_free, Y = sim.coupled_prediction()
    f = rng.normal(scale=1e4, size=24)
    sim.do_step(step, f.reshape(4, 6))
    v_end = sim.wheelset_velocities().reshape(-1)
    np.testing.assert_allclose(v_end, v_free.reshape(-1) + Y @ f, rtol=1e-9, atol=1e-12)
    # Y is the wheelsets' mobility: symmetric positive definite up to the small gyroscopic/Coriolis parts
    assert np.all(np.linalg.eigvals(0.5 * (Y + Y.T)).real > 0)


def test_trapezoidal_matches_matrix_exponential(crh380a):
    """Free vibration of the sprung masses (wheelsets held by their static loads, all vehicle modes
    excited) over 1.5 s with h = 1 ms against the exact solution expm(A t) of the same linear system:
    max error < 0.2 % of the initial car-body offset (measured 0.05 %)."""
    sim = _coupled(crh380a, curve_radius=0.0)
    _, loads = sim.model.quasi_static_support_loads()
    x0 = np.zeros(2 * N_DOF)
    x0[dof(CARBODY, "z")] = 0.02
    x0[dof(CARBODY, "y")] = 0.01
    x0[dof(CARBODY, "roll")] = 0.005
    x0[dof(1, "pitch")] = 0.002
    sim.state.q[:] = x0[:N_DOF]
    m = sim.model
    Minv = np.diag(1 / np.diag(m.M))
    A = np.block([[np.zeros((N_DOF, N_DOF)), np.eye(N_DOF)], [-Minv @ m.K, -Minv @ m.C]])
    T = 1.5
    for _ in range(1500):
        sim.do_step(1e-3, loads)
    # the wheelsets are not held (they are loaded): the exact solution is of the same free system
    exact = scipy.linalg.expm(A * T) @ x0
    assert np.max(np.abs(sim.state.q - exact[:N_DOF])) < 0.002 * 0.02


def test_replay_after_state_copy_is_bit_identical(crh380a):
    sim = _coupled(crh380a, curve_radius=3000.0, cant=0.1)
    _, loads = sim.model.quasi_static_support_loads()
    rng = np.random.default_rng(2)
    for _ in range(20):
        sim.state.ground_acc[:] = rng.normal(size=3)
        sim.do_step(1e-3, loads)
    saved = sim.state.copy()
    forcing = rng.normal(size=(30, 3))
    runs = []
    for _ in range(2):
        sim.state = saved.copy()
        for a in forcing:
            sim.state.ground_acc[:] = a
            sim.do_step(1e-3, loads * 1.01)
        runs.append(sim.state.q.copy())
    assert np.array_equal(runs[0], runs[1])


class _CoupledOnRigidRails:
    """The coupled-mode vehicle driven as the master drives it on rails that do not move: announced v_free
    and Y for the step, the contact step with the previous step's contact memory, loads set back as
    inputs (a contact.stepping.CoupledSystem, so that contact events are localised the same way)."""

    def __init__(self, vehicle, solver):
        self.vehicle, self.solver, self.last = vehicle, solver, None
        self.contact_state = vehicle.state.wheels.state.copy()

    @property
    def time(self):
        return self.vehicle.state.time

    def step(self, dt):
        sim = self.vehicle
        v_free, Y = sim.coupled_prediction(dt)
        memory = (dict(previously_loaded=sim.state.wheels.loaded_points,
                       previous_state=self.contact_state.reshape(4, 2), previous_loads=sim.state.wheelset_loads)
                  if self.last is None else self.last.memory())
        self.last = self.solver.solve(sim.wheelset_positions(), sim.wheelset_velocities(), v_free, Y,
                                      sim.track.speed, dt, **memory)
        sim.do_step(dt, self.last.wheelset_loads)
        self.contact_state = self.last.state.reshape(-1).copy()
        return self.contact_state

    def snapshot(self):
        return self.vehicle.state.copy(), self.last, self.contact_state.copy()

    def restore(self, snap):
        self.vehicle.state, self.last, self.contact_state = snap[0].copy(), snap[1], snap[2].copy()

    def release(self, snap):
        pass


def test_coupled_interface_reproduces_rigid_track(crh380a, geometry_043):
    """The coupled-mode interface driven like the master with a rigid track (zero rail motion and
    mobility): the same contact step (contact.interface) and event localisation (contact.stepping.
    advance) as the rigid_track mode, fed with the announced v_free and Y. Same trajectory as the
    rigid_track mode to 1e-12 m over 0.3 s with lateral shaking (a flange contact attempted and rolled
    back at 136 ms)."""
    from contact.stepping import advance
    from vehicle_fmu.model import RIGID_TRACK
    kw = dict(curve_radius=10000.0, geometry=geometry_043)
    rigid = VehicleSimulator(crh380a, contact_mode=RIGID_TRACK, **kw)
    coupled = VehicleSimulator(crh380a, contact_mode=COUPLED, **kw)
    coupled.state = rigid.state.copy()
    system = _CoupledOnRigidRails(coupled, rigid.contact_solver)
    events = 0
    for i in range(300):
        a = (0.0, 3.0 * np.sin(20.0 * i * 1e-3), 0.0)
        rigid.state.ground_acc[:] = a
        coupled.state.ground_acc[:] = a
        rigid.do_step(1e-3)
        events += len(advance(system, 1e-3, rigid.event_tolerance))
        assert np.array_equal(rigid.state.wheels.state, system.contact_state)
    assert np.max(np.abs(rigid.state.q - coupled.state.q)) < 1e-12
    assert np.max(np.abs(rigid.state.q[[19, 25]])) > 1e-6       # the wheelsets did move laterally


def test_state_copy_is_deep_for_every_field(crh380a):
    """VehicleState.copy (explicit array copies) gives a copy equal to copy.deepcopy field by field and
    sharing no array with the original, for every dataclass field (so that a new field cannot be
    forgotten silently)."""
    import copy
    import dataclasses
    sim = _coupled(crh380a, curve_radius=3000.0)
    s = sim.state
    s.ground_acc[:] = (0.1, 0.2, 0.3)
    s.wheels.gap[:] = 1e-4
    s.wheels.lcp_residual = 1e-7
    s.derailed, s.max_abs_relative_lateral = True, 0.004
    c, d = s.copy(), copy.deepcopy(s)
    for obj, ref, orig in ((c, d, s), (c.wheels, d.wheels, s.wheels)):
        for f in dataclasses.fields(orig):
            a, b, o = getattr(obj, f.name), getattr(ref, f.name), getattr(orig, f.name)
            if isinstance(o, np.ndarray):
                assert a is not o and not np.shares_memory(a, o), f.name
                assert a.dtype == o.dtype and np.array_equal(a, b), f.name
            elif not dataclasses.is_dataclass(o):
                assert a == b, f.name


def test_prediction_memo_follows_every_state_change(crh380a):
    """The coupled prediction and the next do_step share one free-step evaluation, memoised on the
    exact state and ground acceleration: results are bit-identical to a simulator that never predicts,
    also after in-place edits of the state arrays and of the ground acceleration."""
    kw = dict(curve_radius=3000.0, cant=0.1)
    a, b = _coupled(crh380a, **kw), _coupled(crh380a, **kw)
    _, loads = a.model.quasi_static_support_loads()
    rng = np.random.default_rng(3)
    for i in range(30):
        g = rng.normal(size=3)
        a.state.ground_acc[:] = g
        b.state.ground_acc[:] = g
        v_free, _ = a.coupled_prediction()
        if i % 3 == 1:              # in-place edits after the prediction: the memo must not be used
            a.state.ground_acc[1] += 0.5
            b.state.ground_acc[1] += 0.5
            a.state.q[dof(CARBODY, "y")] += 1e-4
            b.state.q[dof(CARBODY, "y")] += 1e-4
            assert not np.array_equal(a.coupled_prediction()[0], v_free)
        a.do_step(1e-3, loads)
        b.do_step(1e-3, loads)
        assert np.array_equal(a.state.q, b.state.q) and np.array_equal(a.state.v, b.state.v)
    fresh = _coupled(crh380a, **kw)
    fresh.state = a.state.copy()
    assert np.array_equal(fresh.coupled_prediction()[0], a.coupled_prediction()[0])


def test_non_finite_state_fails_the_step(crh380a):
    """A blown-up (non-finite) state raises ValueError in the solve, as scipy's lu_solve check did."""
    sim = _coupled(crh380a)
    sim.state.v[dof(CARBODY, "roll")] = np.inf
    with np.errstate(invalid="ignore", over="ignore"), pytest.raises(ValueError, match="infs or NaNs"):
        sim.do_step(1e-3)
    sim.state.v[dof(CARBODY, "roll")] = 0.0
    sim.state.ground_acc[:] = (0.0, np.nan, 0.0)
    with np.errstate(invalid="ignore"), pytest.raises(ValueError, match="infs or NaNs"):
        sim.coupled_prediction()
