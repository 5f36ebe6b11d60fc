"""`python -m orchestrator ground-motion`: summary (text and JSON), FMPy export, Fig. 6 plot, errors."""
import json
import subprocess
import sys

import numpy as np
import pytest
from fmpy.util import read_csv

from orchestrator.cli import main
from orchestrator.ground_motion import G_MPS2, read_at2


def run_cli(capsys, *argv):
    code = main(["ground-motion", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_records_json_export_and_plot(ground_motion_dir, tmp_path, capsys):
    d = ground_motion_dir
    files = [d / "RSN77_SFERN_PULDWN-up.AT2", d / "RSN77_SFERN_PUL254-hor2.AT2", d / "RSN77_SFERN_PUL164-hor1.AT2"]
    csv, png = tmp_path / "quake.csv", tmp_path / "gm.png"
    code, out, _ = run_cli(capsys, *files, "--azimuth", 164, "--json", "--export", csv, "--plot", png)
    assert code == 0
    report = json.loads(out)
    comps = report["components"]
    h1 = read_at2(files[2]).acc_mps2
    v = read_at2(files[0]).acc_mps2
    # travel along the PUL164 sensor: x is that component, z the DWN vertical (sign flipped)
    assert comps["x"]["pga_g"] == pytest.approx(np.max(np.abs(h1)) / G_MPS2, rel=1e-9)
    assert comps["z"]["pga_g"] == pytest.approx(np.max(np.abs(v)) / G_MPS2, rel=1e-9)
    assert report["source"]["orientations_deg"] == {"h1": 254.0, "h2": 164.0, "v": "DWN"}
    assert "D5-95" in report["duration_measure"]
    for key in ("pga_g", "pgv_mps", "pgd_m", "d5_95_s", "arias_mps"):
        assert comps["y"][key] > 0
    traj = read_csv(csv)
    assert traj.dtype.names == ("time", "ground_acc_x", "ground_acc_y", "ground_acc_z")
    assert traj.size == 4172 and traj["time"][1] == pytest.approx(0.01)
    np.testing.assert_allclose(traj["ground_acc_x"], h1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(traj["ground_acc_z"], -v, rtol=1e-9, atol=1e-12)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_vertical_named_explicitly_and_processing(ground_motion_dir, tmp_path, capsys):
    d = ground_motion_dir
    csv = tmp_path / "q.csv"
    code, out, _ = run_cli(capsys, d / "RSN1690_NORTH151_SYL090-hor1.AT2", d / "RSN1690_NORTH151_SYL360-hor2.AT2",
                           "--vertical", d / "RSN1690_NORTH151_SYL-UP.AT2", "--dt", 0.005, "--scale-pga", 0.3,
                           "--scale-component", "y", "--baseline", "displacement", "--export", csv, "--json")
    assert code == 0
    report = json.loads(out)
    assert report["dt_s"] == pytest.approx(0.005)
    assert report["components"]["y"]["pga_g"] == pytest.approx(0.3, rel=1e-9)
    assert abs(report["components"]["y"]["final_velocity_mps"]) < 1e-3  # baseline before resampling/scaling
    assert read_csv(csv).size == report["n_samples"] == 3997


def test_two_column_files_with_orientations(tmp_path, capsys):
    t = np.arange(0, 4.0, 0.01)
    north, east, up = 100 * np.sin(2 * np.pi * t), 50 * np.cos(2 * np.pi * t), 20 * np.sin(6 * t)  # cm/s²
    for name, values in (("n.txt", north), ("e.txt", east), ("v.txt", up)):
        np.savetxt(tmp_path / name, np.column_stack([t, values]), header="time acc", comments="# ")
    code, _, err = run_cli(capsys, tmp_path / "n.txt", tmp_path / "e.txt", "--vertical", tmp_path / "v.txt",
                           "--unit", "cm/s2")
    assert code == 2 and "sensor bearing" in err
    csv = tmp_path / "q.csv"
    code, out, err = run_cli(capsys, tmp_path / "n.txt", tmp_path / "e.txt", "--vertical", tmp_path / "v.txt",
                             "--unit", "cm/s2", "--orientations", 0, 90, "--azimuth", 90, "--export", csv)
    assert code == 0, err
    traj = read_csv(csv)
    np.testing.assert_allclose(traj["ground_acc_x"], east / 100, atol=1e-9)  # travel east
    np.testing.assert_allclose(traj["ground_acc_y"], north / 100, atol=1e-9)  # left = north
    np.testing.assert_allclose(traj["ground_acc_z"], up / 100, atol=1e-9)


def test_synthetic_text_output(tmp_path, capsys):
    code, out, _ = run_cli(capsys, "--synthetic", "--seed", 5, "--duration", 20, "--peak-time", 8,
                           "--pga-y", 0.4, "--export", tmp_path / "s.csv")
    assert code == 0
    assert "PGA (g)" in out and "D5-95" in out and "Arias" in out
    row_y = next(line for line in out.splitlines() if line.startswith("y "))
    assert float(row_y.split()[1]) == pytest.approx(0.4, abs=5e-4)
    traj = read_csv(tmp_path / "s.csv")
    assert traj["time"][-1] == pytest.approx(20.0)


@pytest.mark.parametrize("argv, message", [
    (["missing.AT2", "b.AT2", "c.AT2"], "missing.AT2: ground-motion file not found"),
    ([], "give three component files"),
    (["--synthetic", "--duration", "-3"], "--duration must be > 0"),
])
def test_errors_are_one_line_with_exit_code_2(capsys, argv, message):
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and message in err and err.startswith("error: ") and "Traceback" not in err


def test_mismatched_lengths_need_align(ground_motion_dir, capsys):
    d = ground_motion_dir
    files = [d / "RSN753_LOMAP_CLS000-hor1.AT2", d / "RSN753_LOMAP_CLS090-hor2.AT2", d / "RSN753_LOMAP_CLS-UP.AT2"]
    code, _, err = run_cli(capsys, *files)
    assert code == 2 and "NPTS=7997" in err and "--align" in err
    code, out, _ = run_cli(capsys, *files, "--align", "pad", "--json")
    assert code == 0 and json.loads(out)["n_samples"] == 7999


def test_module_entry_point_runs(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "ground-motion", "--synthetic", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["components"]["y"]["pga_g"] == pytest.approx(0.66, rel=1e-9)
    assert report["components"]["z"]["pga_g"] == pytest.approx(0.16, rel=1e-9)
