"""Bridge-only verification modes: moving constant forces (against Frýba's closed form) and the
design code's added mass (against the frequency of the heavier beam)."""
import json

import numpy as np
import pytest

from orchestrator.fmu_driver import FmuInstance
from orchestrator.results import read_timeseries
from orchestrator.scenario import scenario_from_dict
from orchestrator.verification import fryba_midspan, run_bridge_only

SPEED = 300 / 3.6


def _vehicle():
    from vehicle_fmu.params import load_vehicle
    return load_vehicle()


def test_moving_forces_mode_matches_fryba(project_fmu_dir, tmp_path):
    """Four axle loads over the undamped 32 m span (16 beam elements). Measured: peak midspan
    deflection within 0.011 % of the modal series, history within 0.08 % of the peak."""
    entry = 0.05
    s = scenario_from_dict({"simulation": {"duration": 0.75}, "bridge": {"position": 10.0, "entry_time": entry,
                            "fmu_parameters": {"damping_ratio": 0.0}}, "track": {"curve_radius": 0.0},
                            "ground_motion": {"source": "none"}})
    out = run_bridge_only(s, tmp_path, "moving_forces", fmu_dir=project_fmu_dir)
    assert out.summary["verdict"].startswith("n/a")
    d = read_timeseries(tmp_path / "timeseries.csv")
    p = _vehicle()
    lb, lw = p.half_bogie_spacing, p.half_wheelbase
    lag = np.array([0.0, 2 * lw, 2 * lb, 2 * lb + 2 * lw]) / SPEED
    # the step's loads sit at the mid-step positions: compare at the step midpoints
    ref = fryba_midspan(d["time"] - 0.5e-3, entry + lag, p.total_mass * 9.81 / 4, 32.0, 3.45e10 * 10.947, 33_900.0,
                        SPEED)
    z = d["midspan_disp_z"]
    print("peaks", z.min(), ref.min(), "max diff / peak", np.max(np.abs(z - ref)) / abs(ref.min()))
    assert z.min() == pytest.approx(ref.min(), rel=0.002)
    assert np.max(np.abs(z - ref)) < 0.005 * abs(ref.min())


def test_added_mass_mode_lowers_the_frequency_as_the_heavier_beam(project_fmu_dir, tmp_path):
    s = scenario_from_dict({"simulation": {"duration": 0.05}, "ground_motion": {"source": "synthetic", "seed": 2}})
    out = run_bridge_only(s, tmp_path, "added_mass", fmu_dir=project_fmu_dir)
    summary = json.loads((tmp_path / "summary.json").read_text())
    m0 = 33_900.0
    added = _vehicle().total_mass / 32.0
    assert summary["bridge_parameters"]["mass_per_length"] == pytest.approx(m0 + added)
    with FmuInstance(project_fmu_dir / "bridge.fmu", "b0") as plain, \
            FmuInstance(project_fmu_dir / "bridge.fmu", "b1", {"mass_per_length": m0 + added,
                        "polar_inertia_per_length": summary["bridge_parameters"]["polar_inertia_per_length"]}) as heavy:
        f0, f1 = plain.get_value("mode_frequency[1]"), heavy.get_value("mode_frequency[1]")
    # the same beam with a uniformly larger mass: f ∝ 1/sqrt(m) for every mode
    assert f1 / f0 == pytest.approx(np.sqrt(m0 / (m0 + added)), rel=1e-6)
    d = read_timeseries(tmp_path / "timeseries.csv")
    assert d["time"].size == 50 and np.all(d["load_position[1]"] == -1.0)
    assert out.summary["status"] == "completed"


def test_added_mass_with_moving_forces_matches_fryba_on_the_heavier_beam(project_fmu_dir, tmp_path):
    """added_mass_moving_forces = the axle loads moving over the beam with the vehicle's mass added:
    Frýba's modal series for the beam of mass m0 + M_vehicle / L (undamped, no earthquake); peak within
    0.2 % and the history within 0.5 % of the peak, as for moving_forces."""
    entry = 0.05
    s = scenario_from_dict({"simulation": {"duration": 0.75}, "bridge": {"position": 10.0, "entry_time": entry,
                            "fmu_parameters": {"damping_ratio": 0.0}}, "track": {"curve_radius": 0.0},
                            "ground_motion": {"source": "none"}})
    run_bridge_only(s, tmp_path, "added_mass_moving_forces", fmu_dir=project_fmu_dir)
    d = read_timeseries(tmp_path / "timeseries.csv")
    p = _vehicle()
    lb, lw = p.half_bogie_spacing, p.half_wheelbase
    lag = np.array([0.0, 2 * lw, 2 * lb, 2 * lb + 2 * lw]) / SPEED
    ref = fryba_midspan(d["time"] - 0.5e-3, entry + lag, p.total_mass * 9.81 / 4, 32.0, 3.45e10 * 10.947,
                        33_900.0 + p.total_mass / 32.0, SPEED)
    z = d["midspan_disp_z"]
    assert z.min() == pytest.approx(ref.min(), rel=0.002)
    assert np.max(np.abs(z - ref)) < 0.005 * abs(ref.min())
