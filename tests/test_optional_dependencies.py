"""A fresh machine without the optional system libraries: the tests that need them skip with the reason.

openseespy's Linux wheel loads ``openseespylinux.opensees``, a compiled module linked against the system
BLAS/LAPACK (Debian ``libblas3 liblapack3``). Without them that import fails and openseespy re-raises
it as ``RuntimeError: Failed to import openseespy on Linux.``, which ``pytest.importorskip`` does not
catch (collection would abort and no test would run). The check runs the OpenSees test module
beside a small other one, as the suite does. Simulated here without touching the system: a
stand-in ``openseespylinux`` package earlier on ``sys.path`` fails the way the missing ``libblas.so.3``
makes it fail.
"""
import os
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def test_opensees_comparison_skips_with_reason_without_blas(tmp_path):
    fake = tmp_path / "openseespylinux"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "opensees.py").write_text(
        'raise ImportError("libblas.so.3: cannot open shared object file: No such file or directory")\n')
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider",
                           "tests/bridge_fmu/test_opensees.py", "tests/vbi_common/test_checks.py"], cwd=REPO_ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "1 skipped" in out and " passed" in out, out   # the other tests still run
    assert "libblas3 liblapack3" in out and "Failed to import openseespy" in out, out
