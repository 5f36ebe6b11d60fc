"""Run a co-simulation scenario (vehicle.fmu + bridge.fmu through the wheel-rail contact).

Writes into --output: timeseries.csv (streamed), events.json, summary.json (peaks against the
running-safety thresholds, real-time factor, verdict, where the run stopped), scenario.toml (the
resolved scenario) and the plots vehicle_response.png / bridge_vehicle_response.png. Ctrl-C stops
the run cleanly with everything written so far.

--mode picks what is solved: coupled (default: the two FMUs), monolithic (the same equations on the
FMUs' numerical cores in one process, a verification reference), moving_forces, added_mass or
added_mass_moving_forces (the bridge FMU alone with the vehicle replaced by moving static axle loads, by
added deck mass without its weight, or by both: the like-for-like comparison of a coupled run).
"""
from pathlib import Path

NAME = "run"


def add_common_arguments(parser, default_output):
    parser.add_argument("--output", type=Path, default=Path(default_output),
                        help=f"result folder (default: {default_output})")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time in s (default: the scenario's simulation.duration)")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="folder with vehicle.fmu and bridge.fmu (default: fmus/, else built into a cache)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--mode", choices=("coupled", "monolithic", "moving_forces", "added_mass",
                                           "added_mass_moving_forces"),
                        default="coupled", help="what to solve (default: coupled co-simulation)")


def add_arguments(parser):
    parser.add_argument("scenario", type=Path, help="scenario TOML file")
    add_common_arguments(parser, "results")


def execute(scenario, args) -> int:
    """Run ``scenario`` with the common options; print where the results are and the verdict.

    Checked before any work: ``--duration`` (a finite time > 0), ``--output`` (a folder that can be
    written); then the plausibility warnings of :func:`orchestrator.scenario.plausibility_warnings`.
    A file-system error during the run (disk full, folder removed) ends it with a one-line error."""
    import sys
    import time

    from orchestrator.commands._paths import check_output_folder, os_reason
    from orchestrator.fmu_driver import FmuError
    from orchestrator.master import run_scenario
    from orchestrator.scenario import plausibility_warnings
    from vbi_common import InputError, require_positive

    if args.duration is not None:
        require_positive("--duration", args.duration, "s")
    check_output_folder("--output", args.output)
    plausibility_warnings(scenario, args.duration)
    started = time.time()
    try:
        if args.mode == "coupled":
            outcome = run_scenario(scenario, args.output, duration=args.duration, fmu_dir=args.fmu_dir,
                                   progress=not args.no_progress)
        elif args.mode == "monolithic":
            from orchestrator.monolithic import run_monolithic
            outcome = run_monolithic(scenario, args.output, duration=args.duration, progress=not args.no_progress)
        else:
            from orchestrator.verification import run_bridge_only
            outcome = run_bridge_only(scenario, args.output, args.mode, duration=args.duration,
                                      fmu_dir=args.fmu_dir)
    except FmuError as exc:
        summary = Path(args.output) / "summary.json"
        wrote = summary.is_file() and summary.stat().st_mtime >= started - 1.0
        where = f"results so far are in {args.output}" if wrote else f"no results were written to {args.output}"
        print(f"error: the co-simulation stopped: {exc}; {where}", file=sys.stderr)
        return 1
    except OSError as exc:
        raise InputError(f"the run stopped on a file-system error: {os_reason(exc)} (results folder "
                         f"{args.output})") from None
    s = outcome.summary
    print(f"results in {args.output}: simulated {s['simulated_time_s']:.3f} s in {s['wall_time_s']:.1f} s "
          f"(real-time factor {s['real_time_factor']:.2f}), {s['events']} contact events")
    for name, peak in s["peaks"].items():
        print(f"  {name}: peak {peak['value']:.3f} (threshold {peak['threshold']}) "
              f"{'pass' if peak['pass'] else 'FAIL'}")
    assessed = s.get("assessed_peaks")
    if assessed:
        print("  filtered as EN 14363 / UIC 518 assess them (not part of the verdict):")
        for name in ("derailment_factor_2m", "offload_factor_20hz"):
            peak = assessed[name]
            value = "n/a" if peak["value"] is None else f"{peak['value']:.3f}"
            verdict = {True: "pass", False: "FAIL", None: peak.get("note", "")}[peak["pass"]]
            print(f"  {name}: peak {value} (threshold {peak['threshold']}) {verdict}")
    print(f"verdict: {s['verdict']} ({s['stop_reason']})")
    return 0


def run(args) -> int:
    from orchestrator.scenario import load_scenario

    return execute(load_scenario(args.scenario), args)
