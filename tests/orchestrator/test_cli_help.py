"""Help texts, program name and a closed standard output of the command line (issue 13)."""
import io
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.cli import build_parser, main, plain_text, summary_line

REPO_ROOT = Path(__file__).resolve().parents[2]


def _subcommand_parsers(prog="python -m orchestrator"):
    parser = build_parser(prog)
    action = next(a for a in parser._actions if a.dest == "command")
    return parser, action


def test_overview_gives_each_command_a_whole_sentence(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"], prog="python -m orchestrator")
    assert exc.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    # the demo's line used to stop at the docstring's first line break ("... over a 32 m")
    assert "over a 32 m simply supported bridge on a 10 000 m curve" in out
    assert "synthetic earthquake)." in out
    _, action = _subcommand_parsers()
    for choice in action._choices_actions:
        assert choice.help.endswith("."), (choice.dest, choice.help)


def test_descriptions_have_no_sphinx_markup():
    _, action = _subcommand_parsers()
    for name, sub in action.choices.items():
        text = sub.format_help()
        assert "``" not in text and ":mod:`" not in text and ":class:`" not in text, (name, text)
    text = action.choices["build-fmus"].format_help()
    assert "see orchestrator.fmu_build" in text and "`<pkg>/fmu_spec.py`" in text


def test_plain_text_and_summary_line():
    assert plain_text("a ``b`` :mod:`c.d` :class:`~e.F` :func:`g <h.g>`") == "a `b` c.d F g"
    assert summary_line("One (e.g. two. three) four.\nfive. Six.\n\nSeven.") == "One (e.g. two. three) four."
    assert summary_line("No full stop\nat all") == "No full stop at all"


def test_program_name_is_how_it_was_invoked(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"], prog="seismic-vbi")
    assert capsys.readouterr().out.startswith("usage: seismic-vbi run ")


@pytest.mark.skipif(shutil.which("seismic-vbi") is None, reason="the seismic-vbi entry point is not installed")
def test_entry_point_calls_itself_seismic_vbi():
    proc = subprocess.run(["seismic-vbi", "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.startswith("usage: seismic-vbi "), proc.stdout + proc.stderr


class _ClosedPipe(io.StringIO):
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")


def test_broken_pipe_in_process_exits_quietly(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    code = main(["contact-geometry", "--y-min", "0", "--y-max", "1", "--y-step", "1"])
    assert code == 141
    assert capsys.readouterr().err == ""


def test_closed_stdout_ends_without_traceback():
    """`... | head -1`: the reader goes away before the command has printed everything."""
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "ground-motion", "--synthetic", "--duration", "5",
                             "--peak-time", "2"], cwd=REPO_ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141, err
    assert err == ""


def test_default_result_folders_are_ignored_by_git():
    if shutil.which("git") is None or not (REPO_ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    proc = subprocess.run(["git", "check-ignore", "demo-results/summary.json", "results/summary.json",
                           "study-fragility/results.csv"], cwd=REPO_ROOT, capture_output=True, text=True)
    assert proc.stdout.split() == ["demo-results/summary.json", "results/summary.json",
                                   "study-fragility/results.csv"], proc.stdout + proc.stderr
