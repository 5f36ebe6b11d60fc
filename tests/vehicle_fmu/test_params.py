"""Vehicle parameter files: the shipped sets load; bad files fail with the field named."""
import json

import pytest

from vbi_common import InputError
from vehicle_fmu.params import DEFAULT_VEHICLE_FILE, load_vehicle


def test_default_is_crh380a(crh380a):
    assert "CRH380A" in crh380a.name
    assert crh380a.wheelset.mass == 1850.0 and crh380a.primary.ky == 6.47e6
    assert crh380a.assumptions, "gaps in the public data must be labelled"


def test_manchester_vehicle(manchester):
    assert manchester.carbody.mass == 32000.0 and manchester.secondary.anti_roll_stiffness == 0.94e6


def _toml_without(tmp_path, section, key):
    lines, out, current = DEFAULT_VEHICLE_FILE.read_text().splitlines(), [], None
    for line in lines:
        s = line.strip()
        if s.startswith("["):
            current = s.split("]")[0].strip("[")
        if current == section and s.split("=")[0].strip() == key:
            continue
        out.append(line)
    path = tmp_path / "v.toml"
    path.write_text("\n".join(out))
    return path


def test_missing_field_named(tmp_path):
    with pytest.raises(InputError, match=r"primary\.kz"):
        load_vehicle(_toml_without(tmp_path, "primary", "kz"))


def test_negative_stiffness_named(tmp_path):
    path = tmp_path / "v.toml"
    path.write_text(DEFAULT_VEHICLE_FILE.read_text().replace("ky = 0.16e6", "ky = -0.16e6"))
    with pytest.raises(InputError, match=r"secondary\.ky"):
        load_vehicle(path)


def test_unknown_file():
    with pytest.raises(InputError, match="vehicle_file"):
        load_vehicle("/nonexistent/vehicle.toml")


def test_json_equivalent(tmp_path, crh380a):
    import tomllib
    path = tmp_path / "v.json"
    path.write_text(json.dumps(tomllib.loads(DEFAULT_VEHICLE_FILE.read_text())))
    assert load_vehicle(path) == crh380a


def test_bump_stop_loaded(crh380a):
    stop = crh380a.lateral_bump_stop
    assert stop.free_play == 0.035 and stop.stiffness == 1.0e6 and stop.cubic_stiffness == 1.0e10
    assert any("bump stop" in a for a in crh380a.assumptions)


@pytest.mark.parametrize("old, new, message", [
    ("free_play = 0.035", "", r"missing field 'lateral_bump_stop\.free_play'"),
    ("free_play = 0.035", "free_play = -0.01", r"lateral_bump_stop\.free_play must lie in \[0\.0, 0\.2\] m"),
    ("free_play = 0.035", "free_play = 0.5", r"lateral_bump_stop\.free_play must lie in \[0\.0, 0\.2\] m"),
    ("stiffness = 1.0e6 ", "stiffness = -1.0e6 ", r"lateral_bump_stop\.stiffness must be >= 0 N/m"),
    ("cubic_stiffness = 1.0e10", "cubic_stiffness = -1.0", r"lateral_bump_stop\.cubic_stiffness must be >= 0"),
    ("stiffness = 1.0e6 ", "stiffness = 0.0 ", None),
])
def test_bad_bump_stop_named(tmp_path, old, new, message):
    text = DEFAULT_VEHICLE_FILE.read_text()
    assert old in text
    path = tmp_path / "v.toml"
    path.write_text(text.replace(old, new))
    if message is None:      # a purely cubic law is allowed; both stiffnesses zero is not
        assert load_vehicle(path).lateral_bump_stop.stiffness == 0.0
        path.write_text(text.replace(old, new).replace("cubic_stiffness = 1.0e10", "cubic_stiffness = 0.0"))
        message = r"lateral_bump_stop\.stiffness and lateral_bump_stop\.cubic_stiffness: at least one must be > 0"
    with pytest.raises(InputError, match=message):
        load_vehicle(path)


def test_missing_bump_stop_table(tmp_path):
    text = DEFAULT_VEHICLE_FILE.read_text()
    path = tmp_path / "v.toml"
    path.write_text(text[:text.index("[lateral_bump_stop]")])
    with pytest.raises(InputError, match=r"missing table '\[lateral_bump_stop\]'"):
        load_vehicle(path)
