"""The paper's first example, short window: CRH380A-type coach at 83.33 m/s on a rigid track with
R = 10 000 m, Loma Prieta 1989 Corralitos (RSN753) scaled to 1.0 g lateral, 1.5-3.2 s (the strong
motion; the record peaks at 2.6 s). At 1.0 g the full run from 0 s (with the lateral bump stops and the
drift-free contact of issue 10) lifts wheels 4 and 8 at 2.41 s and wheels 1, 2, 3, 5, 7 at 2.66 s. Checks lift-off and recontact with exactly zero normal force and a
positive gap while separated, flange contact on the opposite wheel during a lift-off, and the safety
factor histories. (The full 40 s run is examples/vehicle_rigid_track.py.)"""
import numpy as np
import pytest

from vehicle_fmu.model import VehicleSimulator
from vehicle_fmu.runs import run_ground_motion


@pytest.fixture(scope="module")
def quake_window(ground_motion_dir, crh380a, geometry_043):
    from orchestrator.ground_motion import load_record_set
    d = ground_motion_dir
    gm = load_record_set(d / "RSN753_LOMAP_CLS000-hor1.AT2", d / "RSN753_LOMAP_CLS090-hor2.AT2",
                         d / "RSN753_LOMAP_CLS-UP.AT2", azimuth_deg=90.0, align="trim")
    scale = 1.0 * 9.81 / np.max(np.abs(gm.acc_y))
    sim = VehicleSimulator(crh380a, geometry=geometry_043, speed=83.33, curve_radius=10000.0)
    return run_ground_motion(sim, lambda t: scale * gm.at(t), 1.5, 3.2), sim


def test_lift_off_and_recontact(quake_window):
    h, sim = quake_window
    N, gap, state = h["wheel_normal_force"], h["wheel_rail_gap"], h["contact_state"]
    separated = state == 0
    assert separated.any(), "1.0 g lateral should lift a wheel"
    # separated: normal force exactly zero and a positive gap; in contact: gap reported 0
    assert np.all(N[separated] == 0.0) and np.all(gap[separated] > 0.0)
    assert np.all(gap[~separated] == 0.0)
    recontacts = 0
    for i in range(8):
        s = separated[:, i]
        recontacts += int(np.sum(s[:-1] & ~s[1:]))
        if s.any():
            assert N[np.argmax(s):, i].max() > 0.0
    assert recontacts >= 1
    # while a wheel is lifted, its partner on the same axle runs on its flange
    flange = (state == 2) | (state == 3)
    partner = np.arange(8) ^ 1
    assert np.any(separated & flange[:, partner])


def test_safety_histories(quake_window):
    h, sim = quake_window
    qp, off = h["derailment_factor"], h["offload_factor"]
    assert np.all(np.isfinite(qp)) and np.all(np.isfinite(off))
    assert np.all(off[h["contact_state"] == 0] == 1.0)          # fully unloaded while separated
    assert qp.max() > 0.8 and off.max() >= 0.6                    # the paper's thresholds are exceeded
    assert h["lcp_residual"].max() < 1e-6
    # first step, before the strong motion: the wheels carry the weight (sum within 5 %)
    assert h["wheel_normal_force"][0].sum() == pytest.approx(sim.static_wheel_load.sum(), rel=0.05)
    # comfort thresholds of the paper (0.98 radial, 1.28 vertical m/s²): the radial one is exceeded
    assert np.max(np.abs(h["carbody_acc_y"])) > 0.98
