"""Scenario TOML schema: defaults, validation naming the field, round trip of the resolved scenario."""
import tomllib

import pytest

from orchestrator.scenario import (demo_scenario, load_scenario, scenario_from_dict, scenario_to_toml,
                                   write_resolved_scenario)
from vbi_common import InputError


def test_demo_scenario_is_the_papers_second_example():
    s = demo_scenario()
    assert s.vehicle.speed_kmh == 300.0
    assert s.vehicle.speed == pytest.approx(83.333, abs=1e-3)
    assert s.bridge.span_length == 32.0
    assert s.track.curve_radius == 10_000.0
    assert s.bridge.entry_time == "strongest_shaking"
    assert s.ground_motion["source"] == "synthetic"


def test_empty_file_gives_defaults(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("")
    s = load_scenario(path)
    assert s.simulation.coupling_step == 1e-3
    assert s.simulation.event_tolerance == 1e-4


@pytest.mark.parametrize("data, message", [
    ({"bridge": {"span_length": -3}}, "scenario field bridge.span_length must be > 0 m, got -3"),
    ({"simulation": {"duration": 0}}, "scenario field simulation.duration must be > 0 s"),
    ({"simulation": {"coupling_step": 0.5}}, "scenario field simulation.coupling_step must lie in"),
    ({"simulation": {"event_tolerance": 0.01}}, "scenario field simulation.event_tolerance must lie in"),
    ({"vehicle": {"speed_kmh": -1}}, "scenario field vehicle.speed_kmh must lie in"),
    ({"vehicle": {"count": 5}}, "scenario field vehicle.count must be in [1, 4]"),
    ({"vehicle": {"car_length": 2}}, "scenario field vehicle.car_length must lie in"),
    ({"vehicle": {"count": 1.5}}, "scenario field vehicle.count must be an integer"),
    ({"track": {"curve_radius": 50}}, "scenario field track.curve_radius must lie in"),
    ({"track": {"friction_coefficient": 1.5}}, "scenario field track.friction_coefficient must lie in"),
    ({"track": {"restitution_coefficient": -0.1}}, "scenario field track.restitution_coefficient"),
    ({"track": {"wheel_profile": "nope.prw"}}, "scenario field track.wheel_profile: file not found"),
    ({"track": {"gauge": "wide"}}, "scenario field track.gauge must be a number"),
    ({"bridge": {"entry_time": "soon"}}, "scenario field bridge.entry_time must be a time"),
    ({"bridge": {"entry_time": -1.0}}, "scenario field bridge.entry_time must be >= 0 s"),
    ({"vehicle": {"start_position": "x"}}, "scenario field vehicle.start_position must be a number"),
    ({"bridge": {"fmu_parameters": {"E": "x"}}}, "scenario field bridge.fmu_parameters.E must be a finite"),
    ({"ground_motion": {"source": "file"}}, "ground_motion.source must be one of"),
    ({"ground_motion": {"source": "records"}}, "ground_motion.h1 is required"),
    ({"ground_motion": {"source": "synthetic", "pga_g": {"y": 5}}}, "pga_g[y] must lie in"),
    ({"ground_motion": {"source": "none", "seed": 2}}, "source = \"none\" takes no other keys"),
    ({"output": {"every_n_steps": 0}}, "scenario field output.every_n_steps must be in"),
    ({"output": {"plots": 1}}, "scenario field output.plots must be true or false"),
    ({"bridge": {"spn_length": 3}}, "unknown scenario field bridge.spn_length"),
    ({"brige": {}}, "unknown scenario section [brige]"),
])
def test_bad_fields_are_named(data, message):
    with pytest.raises(InputError) as err:
        scenario_from_dict(data)
    assert message in str(err.value)


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[bridge\nspan_length = 3")
    with pytest.raises(InputError, match="invalid TOML"):
        load_scenario(bad)


def test_records_resolved_relative_to_the_scenario_file(tmp_path, ground_motion_dir):
    path = tmp_path / "s.toml"
    path.write_text(f"""
[ground_motion]
source = "records"
h1 = "gm/RSN753_LOMAP_CLS000-hor1.AT2"
h2 = "gm/RSN753_LOMAP_CLS090-hor2.AT2"
v = "gm/RSN753_LOMAP_CLS-UP.AT2"
azimuth_deg = 30.0
align = "trim"
""")
    (tmp_path / "gm").symlink_to(ground_motion_dir)
    s = load_scenario(path)
    gm = s.build_ground_motion()
    assert gm.duration_s > 10
    assert s.to_dict()["ground_motion"]["h2"] == str(tmp_path / "gm/RSN753_LOMAP_CLS090-hor2.AT2")


def test_resolved_scenario_round_trips(tmp_path):
    s = scenario_from_dict({"bridge": {"span_length": 24, "fmu_parameters": {"damping_ratio": 0.02}},
                            "ground_motion": {"source": "synthetic", "seed": 3, "pga_g": {"y": 0.3}},
                            "vehicle": {"start_position": 10}, "simulation": {"duration": 1.5}})
    path = write_resolved_scenario(s, tmp_path / "scenario.toml")
    again = load_scenario(path)
    assert again.to_dict() == s.to_dict()
    assert tomllib.loads(scenario_to_toml(again))["bridge"]["span_length"] == 24.0
