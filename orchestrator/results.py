"""Results of a run: ``timeseries.csv`` (streamed, flushed at least every ``flush_interval_s`` of wall
time and on every stop: normal end, exception, Ctrl-C/SIGTERM through :meth:`RunResults.close`), ``events.json``,
``summary.json`` (peaks against the running-safety thresholds, timing, verdict), ``scenario.toml``
and the plots.

Thresholds (physics.md §6, paper after the Chinese high-speed code 2009): derailment factor Q/P 0.8,
offload factor ΔP/P̄ 0.6, car-body comfort 0.98 m/s² lateral (radial) and 1.28 m/s² vertical.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestrator.scenario import Scenario, write_resolved_scenario

EVENT_KINDS = ("liftoff", "recontact", "flange_contact_start", "flange_contact_end", "impact", "derailment")


@dataclass
class PeakCheck:
    """A peak of |column| (or of the column's maximum) over several columns against a threshold."""
    name: str
    columns: list
    threshold: float
    unit: str = ""
    absolute: bool = True           # compare max |x| (True) or max x (False)
    value: float = 0.0
    time: float = math.nan
    column: str = ""

    def update(self, t, values):
        """Take the row's peak (first maximum) over its values that are not nan (a wheel's Q/P at an
        impact step is nan: not defined there) unless the maximum is infinite; in Python floats (a few
        values per row: cheaper than array calls)."""
        x = values.tolist() if isinstance(values, np.ndarray) else list(values)
        if self.absolute:
            x = [abs(v) for v in x]
        x = [-math.inf if v != v else v for v in x]
        if not x or max(x) == -math.inf:
            return
        peak = max(x)
        if math.isfinite(peak) and (peak > self.value or math.isnan(self.time)):
            self.value = float(peak)
            self.time = float(t)
            self.column = self.columns[x.index(peak)]

    def as_dict(self):
        return {"value": self.value, "threshold": self.threshold, "unit": self.unit,
                "pass": bool(self.value <= self.threshold), "time_s": None if math.isnan(self.time) else self.time,
                "column": self.column}


def safety_peak_checks(columns) -> list:
    """The four running-safety peaks of physics.md §6 over whichever of their columns exist."""
    def pick(prefix):
        return [c for c in columns if c == prefix or c.startswith(prefix + "[")]
    checks = [
        PeakCheck("derailment_factor", pick("derailment_factor"), 0.8, "", absolute=True),
        PeakCheck("offload_factor", pick("offload_factor"), 0.6, "", absolute=False),
        PeakCheck("car_body_lateral_acceleration", pick("carbody_acc_y"), 0.98, "m/s2"),
        PeakCheck("car_body_vertical_acceleration", pick("carbody_acc_z"), 1.28, "m/s2"),
    ]
    return [c for c in checks if c.columns]


@dataclass
class RunResults:
    """Streams a run's results into ``output_dir``; :meth:`close` writes the summary and plots.

    Use as a context manager: an exception (model crash) or Ctrl-C inside the block still closes the
    files (flushing every row written), and the summary says where and why the run stopped. While
    running, rows reach the disk at the latest ``flush_interval_s`` (wall) after being written (0: each
    row at once); only a hard kill of the process can lose the rows of that last interval.
    """
    output_dir: Path
    columns: list
    scenario: Scenario | None = None
    peak_checks: list | None = None
    plot_roles: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    info: dict = field(default_factory=dict)   # extra facts for summary.json (timings, FMU paths, ...)
    flush_interval_s: float = 0.5
    #: {"speed_mps", "static_wheel_load_N"}: add the standards' filtered running-safety peaks
    #: (orchestrator.assessment) to summary.json as "assessed_peaks" when the run closes
    assessment: dict | None = None

    def __post_init__(self):
        self.output_dir = Path(self.output_dir)
        self.output_dir.mkdir(parents=True, exist_ok=True)
        self.columns = ["time"] + [c for c in self.columns if c != "time"]
        if self.peak_checks is None:
            self.peak_checks = safety_peak_checks(self.columns)
        index = {c: i for i, c in enumerate(self.columns)}
        self._peak_index_lists = [[index[c] for c in p.columns] for p in self.peak_checks]
        self._csv = open(self.output_dir / "timeseries.csv", "w", buffering=1 << 16)
        self._csv.write(",".join(self.columns) + "\n")
        self._csv.flush()
        self._flushed_at = time.perf_counter()
        # one row in one %-format call (the same text as f"{x:.10g}" per value, ~2.5x cheaper)
        self._row_format = ",".join(["%.10g"] * len(self.columns)) + "\n"
        self._rows = 0
        self._last_time = math.nan
        self._wall_start = time.perf_counter()
        self._closed = False
        self.summary = None
        if self.scenario is not None:
            write_resolved_scenario(self.scenario, self.output_dir / "scenario.toml")
        self._write_events()

    # -- streaming ------------------------------------------------------------------------------
    def write_row(self, values) -> None:
        """One row: ``values`` in the order of ``columns`` (time first); flushed within ``flush_interval_s``."""
        row = np.asarray(values, dtype=float)
        if row.shape != (len(self.columns),):
            raise ValueError(f"row has {row.size} values, expected {len(self.columns)}")
        values = row.tolist()
        self._csv.write(self._row_format % tuple(values))
        now = time.perf_counter()
        if now - self._flushed_at >= self.flush_interval_s:
            self._csv.flush()
            self._flushed_at = now
        self._rows += 1
        self._last_time = values[0]
        for check, idx in zip(self.peak_checks, self._peak_index_lists):
            check.update(values[0], [values[i] for i in idx])

    def add_event(self, time_s: float, wheel: int, kind: str, **extra) -> None:
        """An event (``kind`` in EVENT_KINDS) of wheel ``wheel`` (1-based) at ``time_s``; events.json is
        rewritten at most twice a second while running, and at :meth:`close`."""
        if kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {kind!r}")
        entry = {"time": float(time_s), "wheel": int(wheel), "kind": kind}
        entry.update({k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in extra.items()})
        self.events.append(entry)
        now = time.perf_counter()
        if now - self._events_written_at > 0.5:       # rewritten at most twice a second (and at close)
            self._write_events()


    def _write_events(self):
        self._events_written_at = time.perf_counter()
        tmp = self.output_dir / "events.json.tmp"
        tmp.write_text(json.dumps(self.events, indent=1))
        tmp.replace(self.output_dir / "events.json")

    # -- closing --------------------------------------------------------------------------------
    def close(self, status: str = "completed", stop_reason: str = "", stopped_at: float | None = None,
              plots: bool | None = None, verdict: str | None = None) -> dict:
        """Close the CSV and write summary.json (and the plots). ``status``: completed, derailed,
        interrupted or crashed. Returns the summary dict."""
        if self._closed:
            return self.summary
        self._closed = True
        self._csv.flush()
        self._csv.close()
        wall = time.perf_counter() - self._wall_start
        simulated = 0.0 if math.isnan(self._last_time) else self._last_time
        peaks = {p.name: p.as_dict() for p in self.peak_checks}
        all_pass = all(p["pass"] for p in peaks.values())
        if verdict is not None and status == "completed":
            pass                                   # given by the caller (e.g. verification modes)
        elif status == "derailed":
            verdict = "derailed"
        elif status in ("interrupted", "crashed"):
            verdict = f"{status} (" + ("thresholds exceeded so far" if not all_pass else "no threshold exceeded so far") + ")"
        else:
            verdict = "safe" if all_pass else "unsafe: " + ", ".join(k for k, p in peaks.items() if not p["pass"])
        self.summary = {
            "status": status,
            "verdict": verdict,
            "stopped_at_s": simulated if stopped_at is None else float(stopped_at),
            "stop_reason": stop_reason or status,
            "simulated_time_s": simulated,
            "wall_time_s": wall,              # the time-stepping loop (FMU loading excluded)
            "real_time_factor": simulated / wall if wall > 0 else math.nan,
            "rows": self._rows,
            "events": len(self.events),
            "peaks": peaks,
        }
        self.summary.update(self.info)
        (self.output_dir / "summary.json").write_text(json.dumps(self.summary, indent=1, default=_json_default))
        self._write_events()
        if self.assessment is not None and self._rows > 1:
            self._assess()
        want_plots = (self.scenario.output.plots if self.scenario is not None else True) if plots is None else plots
        if want_plots and self._rows > 1 and self.plot_roles:
            from orchestrator.plots import plot_run
            try:
                self.summary["plots"] = [str(p.name) for p in plot_run(self.output_dir, self.plot_roles, self.events)]
            except Exception as exc:   # a plotting failure must not lose the run's results
                self.summary["plots_error"] = repr(exc)
            (self.output_dir / "summary.json").write_text(json.dumps(self.summary, indent=1, default=_json_default))
        return self.summary

    def _assess(self):
        """summary["assessed_peaks"] from the written time series (a failure is recorded, not raised:
        it must not lose the run's results)."""
        from orchestrator.assessment import assess
        try:
            self.summary["assessed_peaks"] = assess(read_timeseries(self.output_dir / "timeseries.csv"),
                                                    **self.assessment)
        except Exception as exc:
            self.summary["assessment_error"] = f"{type(exc).__name__}: {exc}"
        (self.output_dir / "summary.json").write_text(json.dumps(self.summary, indent=1, default=_json_default))

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if not self._closed:
            if exc_type is KeyboardInterrupt:
                how = "Ctrl-C" if not exc.args else str(exc.args[0])
                self.close("interrupted", f"interrupted ({how}) at t = {self._last_time:.6g} s")
            elif exc_type is not None:
                self.close("crashed", f"{exc_type.__name__}: {exc} at t = {self._last_time:.6g} s")
            else:
                self.close()
        return False


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(x)


def read_timeseries(path) -> dict:
    """timeseries.csv as {column: array}."""
    path = Path(path)
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
