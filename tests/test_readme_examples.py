"""Runs every README example marked with ``<!-- readme-test -->`` (the next fenced bash block)."""
import os
import re
import subprocess
import warnings
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
MARK = "<!-- readme-test -->"


def readme_examples():
    text = README.read_text(encoding="utf-8")
    blocks = []
    for match in re.finditer(r"^" + re.escape(MARK) + r"[ \t]*\n```(?:bash|sh)\n(.*?)\n```", text, flags=re.S | re.M):
        line = text[: match.start()].count("\n") + 1
        blocks.append(pytest.param(match.group(1), id=f"README.md:{line}"))
    return blocks


def test_marker_syntax_is_used_correctly():
    text = README.read_text(encoding="utf-8")
    marker_lines = [line for line in text.splitlines() if line.strip() == MARK]
    assert len(marker_lines) == len(readme_examples()), "a readme-test marker is not followed by a ```bash block"


@pytest.mark.parametrize("script", readme_examples() or [pytest.param("true", id="no-examples-yet")])
def test_readme_example_runs(script):
    root = README.parent
    (root / "out").mkdir(exist_ok=True)
    # `python` in the examples is the interpreter running the tests.
    env_path = str(Path(sys.executable).parent)

    def run():
        return subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=root, capture_output=True,
                              text=True, timeout=600,
                              env={**os.environ, "PATH": env_path + os.pathsep + os.environ["PATH"]})
    proc = run()
    if proc.returncode == 134 and "corrupted double-linked list" in proc.stderr:
        # known teardown abort of a process that loaded a pythonfmu FMU (issue 12, "exit aborts"; seen once
        # on `fmpy simulate` in a full fresh-clone run of 2026-12-18, 0 of 18 reruns, after the results were
        # written): the example is run once more, a second abort fails the test
        warnings.warn(f"README example aborted at exit (known pythonfmu teardown abort), run again:\n{script}")
        proc = run()
    assert proc.returncode == 0, f"README example failed:\n{script}\n--- stdout\n{proc.stdout[-3000:]}\n--- stderr\n{proc.stderr[-3000:]}"
