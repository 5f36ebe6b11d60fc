"""Wheel flights and impacts of a run, from the contact events and the per-step wheel quantities.

A flight of wheel i starts at its lift-off event (its contact force has gone to zero and its gap has
opened beyond the contact step's lift-off gap, :data:`contact.interface.LIFTOFF_GAP_M`, 10 um) and ends
at its recontact event (the impact that loads it again). Per flight: start and end time (s), duration
(s), peak height (largest normal gap seen at the end of a coupling step, m), the contact state of the
partner wheel (the other wheel of the same wheelset) at lift-off (0 separated, 1 tread, 2 flange,
3 two-point) and the impulse (N s) of the landing impact. A flight still open when the run ends is
reported with ``end_s = None``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["FlightRecorder", "partner_wheel"]


def partner_wheel(wheel: int) -> int:
    """1-based wheel on the other side of the same wheelset (1 <-> 2, 3 <-> 4, ...)."""
    return wheel + 1 if wheel % 2 == 1 else wheel - 1


class FlightRecorder:
    """Collects flights from :meth:`liftoff` / :meth:`recontact` calls and per-step gaps (:meth:`update`)."""

    def __init__(self, n_wheels: int):
        self.n_wheels = n_wheels
        self.open = {}          # wheel -> flight dict
        self.flights = []

    def liftoff(self, wheel: int, time_s: float, partner_state: int, on_bridge: bool = False):
        self.open[wheel] = {"wheel": wheel, "start_s": float(time_s), "end_s": None, "duration_s": None,
                            "peak_height_m": 0.0, "partner_state_at_liftoff": int(partner_state),
                            "on_bridge": bool(on_bridge), "landing_impulse_Ns": None}

    def recontact(self, wheel: int, time_s: float, impulse_Ns: float = 0.0):
        flight = self.open.pop(wheel, None)
        if flight is None:
            return None
        flight["end_s"] = float(time_s)
        flight["duration_s"] = float(time_s) - flight["start_s"]
        flight["landing_impulse_Ns"] = float(impulse_Ns)
        self.flights.append(flight)
        return flight

    def update(self, gaps_m):
        """Per-step wheel gaps (m, 0-based wheel order): the peak height of every open flight."""
        for wheel, flight in self.open.items():
            g = float(gaps_m[wheel - 1])
            if math.isfinite(g) and g > flight["peak_height_m"]:
                flight["peak_height_m"] = g

    def all_flights(self):
        """Closed flights in order of their start, then the open ones."""
        return sorted(self.flights, key=lambda f: f["start_s"]) + sorted(self.open.values(),
                                                                        key=lambda f: f["start_s"])

    def statistics(self) -> dict:
        """Count, total and longest duration (s), highest peak (m) of the closed flights."""
        closed = [f for f in self.flights]
        durations = np.array([f["duration_s"] for f in closed], dtype=float)
        heights = np.array([f["peak_height_m"] for f in closed], dtype=float)
        return {"count": len(closed), "open": len(self.open),
                "total_duration_s": float(durations.sum()) if closed else 0.0,
                "longest_s": float(durations.max()) if closed else 0.0,
                "highest_m": float(heights.max()) if closed else 0.0}
