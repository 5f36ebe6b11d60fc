"""Command line of the project.

Each subcommand is a module in :mod:`orchestrator.commands` that defines

- ``NAME``: the subcommand's name (e.g. ``"contact-geometry"``),
- ``add_arguments(parser)``: fills its :class:`argparse.ArgumentParser`,
- ``run(args) -> int``: does the work and returns the exit code.

Bad input raises :class:`vbi_common.InputError`; it becomes ``error: <message>`` on one line and
exit code 2, never a traceback. A :class:`vbi_common.PlausibilityWarning` (valid but probably not
meant: a PGA of 100 g, a resampling that removes most of the record, ...) is printed as
``warning: <message>`` on one line and the command goes on. A closed standard output (``demo | head -1``) ends the command
quietly with exit code 141 (128 + SIGPIPE, what the shell reports for other tools stopped that way).

The help texts come from the command modules' docstrings: the first sentence of the first paragraph
is the command's line in the overview, the whole docstring (Sphinx roles and literals turned into
plain text) its description. The program name in the usage lines is how it was invoked
(``python -m orchestrator`` or the ``seismic-vbi`` entry point).
"""
import argparse
import importlib
import os
import pkgutil
import re
import sys
import warnings

from vbi_common import InputError, PlausibilityWarning
import orchestrator.commands as _commands


def _command_modules():
    for info in sorted(pkgutil.iter_modules(_commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{_commands.__name__}.{info.name}")
        if hasattr(module, "NAME") and hasattr(module, "run"):
            yield module


def plain_text(doc: str) -> str:
    """A docstring for the terminal: ``literal`` -> `literal`, :role:`a.b` / :role:`~a.b` -> a.b / b,
    :role:`text <target>` -> text."""
    def role(match):
        target = match.group(1)
        named = re.fullmatch(r"(.*?)\s*<[^>]*>", target, flags=re.S)
        if named:
            return named.group(1)
        return target.rsplit(".", 1)[-1] if target.startswith("~") else target
    text = re.sub(r":[a-z]+(?::[a-z]+)?:`([^`]+)`", role, doc)
    return re.sub(r"``([^`]+)``", r"`\1`", text)


def summary_line(doc: str) -> str:
    """The first sentence of the docstring's first paragraph on one line (a full stop inside
    parentheses, or one not followed by a space, does not end it)."""
    paragraph = " ".join(plain_text(doc).strip().split("\n\n", 1)[0].split())
    depth = 0
    for i, ch in enumerate(paragraph):
        depth += (ch == "(") - (ch == ")")
        if ch == "." and depth <= 0 and (i + 1 == len(paragraph) or paragraph[i + 1] == " "):
            return paragraph[:i + 1]
    return paragraph


def default_prog() -> str:
    """How the command line was invoked: ``python -m orchestrator`` or the script's name."""
    name = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    if not name or name in ("__main__.py", "-c") or name.endswith(".py"):
        return "python -m orchestrator"
    return name


def build_parser(prog=None):
    parser = argparse.ArgumentParser(
        prog=prog or default_prog(),
        description="Seismic train-bridge interaction: FMI co-simulation with non-smooth wheel-rail contact.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _command_modules():
        doc = module.__doc__ or ""
        p = sub.add_parser(module.NAME, help=summary_line(doc) if doc.strip() else None,
                           description=plain_text(doc).strip() or None,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _quiet_stdout():
    """After a broken pipe: send what is still buffered for stdout to /dev/null, so that the
    interpreter's final flush does not report the broken pipe once more."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):   # stdout replaced (tests) or already closed
        pass


def main(argv=None, prog=None):
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, PlausibilityWarning):
            print(f"warning: {message}", file=sys.stderr if file is None else file)
        else:
            previous(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("default", PlausibilityWarning)    # once per message and place
        warnings.showwarning = show
        return _main(argv, prog)


def _main(argv, prog):
    try:
        parser = build_parser(prog)
        args = parser.parse_args(argv)
        if not getattr(args, "_run", None):
            parser.print_help()
            return 2
        code = int(args._run(args) or 0)
        sys.stdout.flush()      # a broken pipe shows here, not in the interpreter's final flush
        return code
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _quiet_stdout()
        return 141
