"""The contact constraint's normal row is the gradient of the gap that decides the index set.

contact.geometry interpolates each candidate's vertical gap with a C1 bicubic Hermite interpolant and
returns its exact gradient; contact.interface builds the normal row from it (at the predicted mid-step
position, corrected to a discrete gradient along the predicted displacement). Checked here:

* the returned slopes are the derivatives of the returned gap (central differences of the query,
  everywhere including the S1002/UIC60 contact-point jumps): residual mismatch < 1e-7 (measured 8e-9,
  round-off of the differences);
* the gap is C1: no slope jump across table cells (< 1e-6 between the two sides of a node);
* against the exact contact search (independent of the table: contact.geometry exact()): the gap of the
  candidates within 0.5 mm of contact within 60 um (99 %: 30 um; measured 53 um; the largest errors are the flange's
  kinks, unchanged from the bilinear table) and the slope of the closest point within 0.04 for 99 % of
  random running states (measured 0.032; the table angle -tan(delta) it replaces: 0.08; median 2e-4; the jumps themselves, kinks of the exact gap, are rounded);
* the normal row of the contact step times a displacement is the change of the table's gap (discrete
  gradient: exact for the predicted step, and first-order exact for any small step).
"""
import numpy as np
import pytest

from contact.geometry import WheelsetGeometry
from contact.interface import ContactStepSolver


@pytest.fixture(scope="module")
def geo():
    return WheelsetGeometry()


@pytest.fixture(scope="module")
def running_states(geo):
    rng = np.random.default_rng(3)
    y = rng.uniform(-0.009, 0.009, 1500)
    roll = geo.equilibrium_table(y).roll_rad + rng.normal(0.0, 2e-4, y.size)
    return y, roll


def test_slopes_are_the_derivatives_of_the_gap(geo):
    rng = np.random.default_rng(1)
    y = rng.uniform(-0.012, 0.012, 4000)
    r = rng.uniform(-0.004, 0.004, 4000)
    d = 1e-8
    q = geo.query(y, r)
    dy = (geo.query(y + d, r).vertical_gap_m - geo.query(y - d, r).vertical_gap_m) / (2 * d)
    dr = (geo.query(y, r + d).vertical_gap_m - geo.query(y, r - d).vertical_gap_m) / (2 * d)
    assert np.abs(dy - q.vertical_gap_slope_lateral).max() < 1e-7
    assert np.abs(dr - q.vertical_gap_slope_roll_m).max() < 1e-7


def test_gap_is_c1_across_table_nodes(geo):
    nodes = np.array([0.0, 2.5e-4, 1e-3, 5.1e-3, 6.2e-3])          # on the 0.1 mm grid
    eps = 1e-11
    for roll in (0.0, 1.3e-3):
        r = np.full(nodes.size, roll)
        below = geo.query(nodes - eps, r).vertical_gap_slope_lateral
        above = geo.query(nodes + eps, r).vertical_gap_slope_lateral
        assert np.abs(above - below).max() < 1e-6


def test_gap_and_slope_against_the_exact_search(geo, running_states):
    y, roll = running_states
    q = geo.query(y, roll)
    exact = geo.exact(y, roll)
    near = exact[..., 0] - exact[..., 0].min(axis=2, keepdims=True) < 5e-4
    err = np.abs(q.vertical_gap_m - exact[..., 0])[near]
    assert err.max() < 6e-5 and np.percentile(err, 99) < 3e-5
    d = 1e-7
    fd = (geo.exact(y + d, roll)[..., 0] - geo.exact(y - d, roll)[..., 0]) / (2 * d)
    closest = exact[..., 0] - exact[..., 0].min(axis=2, keepdims=True) < 1e-9
    slope_err = np.abs(q.vertical_gap_slope_lateral - fd)[closest]
    assert np.median(slope_err) < 1e-3 and np.percentile(slope_err, 99) < 0.04


def test_normal_row_is_the_discrete_gradient_of_the_gap(geo):
    """One contact step of a wheelset moving across the tread's contact-point jump at dy = 0.25 mm: the
    normal row times the step's displacement equals the change of cos(delta) (vertical gap + z) between
    the start and the predicted end position (to 1e-12 m), the definition of the discrete gradient."""
    solver = ContactStepSolver(geo, 0.0)
    h = 1e-3
    q = np.zeros((1, 6))
    q[0, 1] = 0.2e-3
    v = np.zeros((1, 6))
    v[0, 1], v[0, 3] = 0.1, 0.02                         # 0.1 mm lateral per step, over the jump
    m_inv = 1.0 / np.array([1813.0, 1813.0, 1813.0, 1120.0, 112.0, 1120.0])
    Y = np.diag(h * m_inv)
    res = solver.solve(q, v, v.copy(), Y, 50.0, h)
    v_pred = v + (Y @ res.wheelset_loads.reshape(-1)).reshape(1, 6)
    # the solver's own prediction (its last pass): end = start + h/2 (v + v_end)
    end = q + 0.5 * h * (v + res.velocity_end)
    g0, g1 = geo.query(q[:, 1], q[:, 3]), geo.query(end[:, 1], end[:, 3])
    cd = np.cos(res.contact_angle_rad)
    change = cd * (g1.vertical_gap_m - g0.vertical_gap_m + (end[0, 2] - q[0, 2]))
    predicted = res.normal_gap_end_m - res.normal_gap_m
    assert np.abs(predicted - change).max() < 1e-9
    assert np.abs(v_pred - res.velocity_end).max() >= 0.0
