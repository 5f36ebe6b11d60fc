"""Cost of the contact-trust change (issue 10): the coupled step of the master, this tree against the
revision before the change, in the same command.

    python benchmarks/bench_contact_trust.py [--baseline aee9054] [--duration 1.0] [--repeats 3]

Each revision runs in its own subprocess (its sources exported with ``git archive`` into a temporary
folder and put first on PYTHONPATH; the compiled kernels are warmed up by a first run that is not
timed): the demo scenario without earthquake in process (orchestrator.monolithic: the master on the
FMUs' numerical cores, no FMI calls, so that the difference is the master and its contact step), the
coupling steps (contact.stepping.advance and the result row) timed without the set-up, on the
embankment and with the coach on the bridge. Prints ms per coupling step (best of ``--repeats``) and
the ratio new / baseline.
"""
import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from orchestrator.coupling import advance
from orchestrator.monolithic import monolithic_system
from orchestrator.scenario import demo_scenario
duration, repeats = float(sys.argv[1]), int(sys.argv[2])
out = {}
for name, start in (("embankment", 0.0), ("bridge", None)):
    sc = demo_scenario()
    sc.ground_motion = {"source": "none"}
    # leading wheelset 2 m onto the deck at t = 0, or on the embankment
    sc.vehicle.start_position = sc.bridge.position + 2.0 if start is None else start
    h, tol = sc.simulation.coupling_step, sc.simulation.event_tolerance
    n = int(round(duration / h))
    best = float("inf")
    for r in range(repeats + 1):
        system = monolithic_system(sc, None)
        begin = getattr(system, "begin_coupling_step", lambda: None)
        t0 = time.perf_counter()
        for _ in range(n):
            begin()
            advance(system, h, tol)
            system.row()
        wall = time.perf_counter() - t0
        if r > 0:                               # the first run compiles and loads: not timed
            best = min(best, wall)
    out[name] = 1e3 * best / n
    solver = system.solver                          # passes of the contact step per step (this tree only)
    if getattr(solver, "steps_solved", 0):
        out[name + " passes"] = solver.passes_solved / solver.steps_solved
print("RESULT " + json.dumps(out))
"""


def export(revision, folder):
    data = subprocess.run(["git", "-C", str(ROOT), "archive", revision], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(folder, filter="data")
    return folder


def measure(source_dir, duration, repeats):
    env = dict(os.environ, PYTHONPATH=str(source_dir))
    done = subprocess.run([sys.executable, "-c", CHILD, str(duration), str(repeats)], cwd=source_dir, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"benchmark run in {source_dir} failed:\n{done.stderr[-2000:]}")
    line = [l for l in done.stdout.splitlines() if l.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT "):])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="aee9054", help="git revision before the change")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds per stretch")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = measure(export(args.baseline, Path(tmp) / "baseline"), args.duration, args.repeats)
    new = measure(ROOT, args.duration, args.repeats)
    print(f"coupled step, demo scenario without earthquake, in process, best of {args.repeats}:")
    for name in base:
        passes = new.get(name + " passes")
        print(f"  {name:10s}  baseline {args.baseline}: {base[name]:.3f} ms/step   this tree: {new[name]:.3f} ms/step"
              f"   ratio {new[name] / base[name]:.2f}"
              + (f"   (contact step passes per coupling step: {passes:.3f})" if passes else ""))


if __name__ == "__main__":
    main()
