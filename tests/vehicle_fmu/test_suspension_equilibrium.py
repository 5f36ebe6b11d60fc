"""The suspension's internal forces are action = reaction on a common line: for any displaced state the
sum of all suspension forces and of their moments about one point vanishes (first order in q, the order
of the linearised model), the stiffness is symmetric (conservative elements) and q = 0 stays the
straight-track equilibrium. Closed forms: rigid-body statics of the force system, no recorded numbers."""
import numpy as np
import pytest

from vehicle_fmu.kinematics import TrackFrames
from vehicle_fmu.multibody import N_BODIES, N_DOF, VehicleModel


def _net_force_and_moment(model, q, g):
    """Resultant force and moment about the ground origin of the generalized forces g (N_DOF) acting on
    the bodies in the displaced state q: body b at O(s_b) + A(s_b) (h_b e_z + u_b), its force and moment
    resolved in the ground frame (exact frame transforms)."""
    tr = model.track
    G, Q = g.reshape(N_BODIES, 6), q.reshape(N_BODIES, 6)
    F, M = np.zeros(3), np.zeros(3)
    for b in range(N_BODIES):
        s = model.arc_offset[b]
        A = tr.rotation(s)
        r = tr.origin(s) + A @ (np.array([0.0, 0.0, model.cg_height[b]]) + Q[b, :3])
        Fb = A @ G[b, :3]
        F += Fb
        M += np.cross(r, Fb) + A @ G[b, 3:]
    return F, M


def _suspension_forces(model, q, line_of_action=True):
    """Generalized suspension forces (springs, preloads, anti-roll bars) of the linearised model at q;
    without ``line_of_action`` the preload is the old fixed-direction pair (control)."""
    K = model.K_suspension + model.K_geometric
    f0 = model.f_suspension0.copy()
    if not line_of_action:
        for el, (G, delta0, R), F0 in zip(model.elements, model._maps, model.preload):
            K_line, f_line = model._preload_line_of_action(el, G, delta0, R, F0)
            K = K - K_line
            f0 = f0 - f_line
    return f0 - K @ q


@pytest.mark.parametrize("vehicle", ["crh380a", "manchester"])
def test_suspension_forces_have_no_resultant_straight_track(vehicle, request):
    """Straight track, random displaced states (1 cm, 10 mrad): the first-order part of the resultant
    force and moment of all suspension forces is zero to round-off (1e-9 of |F0| times the displacement
    scale); the old fixed-direction preload pair left the couple F0 x Delta (control: > 1e-3 F0 m)."""
    p = request.getfixturevalue(vehicle)
    model = VehicleModel(p, TrackFrames(55.0, 0.0, 0.0))
    F0 = max(np.abs(f).max() for f in model.preload)
    rng = np.random.default_rng(11)
    F_zero, M_zero = _net_force_and_moment(model, np.zeros(N_DOF), _suspension_forces(model, np.zeros(N_DOF)))
    assert np.abs(F_zero).max() < 1e-9 * F0 and np.abs(M_zero).max() < 1e-9 * F0
    for _ in range(5):
        q = rng.normal(scale=0.01, size=N_DOF)
        # the net moment is a quadratic in q (linear forces at displaced points): the central difference
        # isolates the first-order part exactly
        Fp, Mp = _net_force_and_moment(model, q, _suspension_forces(model, q))
        Fm, Mm = _net_force_and_moment(model, -q, _suspension_forces(model, -q))
        assert np.abs(Fp - Fm).max() / 2 < 1e-9 * F0
        assert np.abs(Mp - Mm).max() / 2 < 1e-9 * F0
        Fp, Mp = _net_force_and_moment(model, q, _suspension_forces(model, q, line_of_action=False))
        Fm, Mm = _net_force_and_moment(model, -q, _suspension_forces(model, -q, line_of_action=False))
        assert np.abs(Mp - Mm).max() / 2 > 1e-3 * F0


def test_suspension_forces_have_no_resultant_on_a_curve_at_the_design_position(crh380a):
    """R = 2000 m: in the design position the car body is a chord (its ends lb²/(2R) = 19 mm outside
    the bogie centres), the springs are offset; the preloads still form pairs on common lines: resultant
    force and moment zero to 1e-9 of F0 (the old fixed-direction pairs: a couple F0 x Delta0)."""
    model = VehicleModel(crh380a, TrackFrames(55.0, 2000.0, 0.0))
    F0 = max(np.abs(f).max() for f in model.preload)
    z = np.zeros(N_DOF)
    F, M = _net_force_and_moment(model, z, _suspension_forces(model, z))
    assert np.abs(F).max() < 1e-9 * F0 and np.abs(M).max() < 1e-9 * F0
    _, M_old = _net_force_and_moment(model, z, _suspension_forces(model, z, line_of_action=False))
    assert np.abs(M_old).max() > 1e-3 * F0


@pytest.mark.parametrize("radius", [0.0, 2000.0])
def test_stiffness_symmetric_and_design_position_equilibrium(crh380a, radius):
    """The suspension stiffness with the preload terms is symmetric (the elements are conservative:
    a constant-magnitude preload along the spring's end points plus linear springs) to 1e-12 of its
    largest entry; on straight track q = 0 is the equilibrium (residual only on the wheelsets)."""
    model = VehicleModel(crh380a, TrackFrames(55.0, radius, 0.0))
    K = model.K_suspension + model.K_geometric
    assert np.abs(K - K.T).max() < 1e-12 * np.abs(K).max()
    if radius == 0.0:
        others = [i for i in range(N_DOF) if i // 6 < 3]
        assert np.abs(model.f_static[others]).max() < 1e-6 * crh380a.total_mass * 9.81


def _finite_length_spring_forces(model, q, L):
    """Exact (non-linear) generalized forces of all springs and preloads on straight track, each element
    a spring of length L: preload |F0| along the line from its lower to its upper end (one end in the
    spring plane, the other L away along the axis on the bogie, rotating with it), elastic force
    (K + |F0|/L P) Delta at the plane points (K the loaded stiffness, P the transverse projector);
    finite rotations exp(skew(theta)). Anti-roll bars excluded."""
    import scipy.linalg
    Q = q.reshape(N_BODIES, 6)
    rot = [scipy.linalg.expm(np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])) for t in Q[:, 3:]]
    cg = [np.array([model.arc_offset[b], 0.0, model.cg_height[b]]) + Q[b, :3] for b in range(N_BODIES)]
    out = np.zeros((N_BODIES, 6))

    def apply(b, point, force):
        out[b, :3] += force
        out[b, 3:] += np.cross(point - cg[b], force)

    for el, F0 in zip(model.elements, model.preload):
        u, lo = el.upper, el.lower
        Pu, Pl = cg[u] + rot[u] @ el.p_upper, cg[lo] + rot[lo] @ el.p_lower
        F = np.linalg.norm(F0)
        e = -F0 / F
        if el.far_end == lo:
            T, B = Pu, cg[lo] + rot[lo] @ (el.p_lower - L * e)
        else:
            T, B = cg[u] + rot[u] @ (el.p_upper + L * e), Pl
        n = (T - B) / np.linalg.norm(T - B)
        apply(u, T, F * n)
        apply(lo, B, -F * n)
        K_el = np.diag(el.stiffness) + F / L * (np.eye(3) - np.outer(e, e))
        f_el = K_el @ (Pu - Pl)
        apply(u, Pu, -f_el)
        apply(lo, Pl, f_el)
    return out.reshape(-1)


@pytest.mark.parametrize("L", [0.15, 0.5, 3.0])
def test_linearised_suspension_is_the_finite_length_spring(crh380a, L):
    """The model's suspension stiffness (springs, preload arms, line-of-action terms; anti-roll bars
    subtracted) is the Jacobian of the exact finite-length spring forces at q = 0 for any spring length
    (central differences, 1e-6 of the largest entry): the spring length drops out, as derived in
    multibody._preload_line_of_action; the constant forces are the preloads (1e-9). Control: the old
    fixed-direction preload differs by the line-of-action terms."""
    model = VehicleModel(crh380a, TrackFrames(55.0, 0.0, 0.0))
    K_bars = np.zeros((N_DOF, N_DOF))
    for g in model._anti_roll_rows():
        K_bars += crh380a.secondary.anti_roll_stiffness * np.outer(g, g)
    K_model = model.K_suspension + model.K_geometric - K_bars
    f0 = _finite_length_spring_forces(model, np.zeros(N_DOF), L)
    assert np.abs(f0 - model.f_suspension0).max() < 1e-9 * np.abs(f0).max()
    eps = 1e-6
    J = np.empty((N_DOF, N_DOF))
    for j in range(N_DOF):
        dq = np.zeros(N_DOF)
        dq[j] = eps
        J[:, j] = (_finite_length_spring_forces(model, dq, L) - _finite_length_spring_forces(model, -dq, L)) / (2 * eps)
    assert np.abs(-J - K_model).max() < 1e-6 * np.abs(K_model).max()
    # control: without the line-of-action terms (the old fixed-direction preload) it is not
    K_line = sum(model._preload_line_of_action(el, G, d0, R, F0)[0]
                 for el, (G, d0, R), F0 in zip(model.elements, model._maps, model.preload))
    assert np.abs(-J - (K_model - K_line)).max() > 1e-2 * np.abs(K_line).max()
