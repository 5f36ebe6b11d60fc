"""Event-localising time stepping of a system with unilateral contacts (model-independent).

:func:`advance` runs a :class:`CoupledSystem` (all FMUs plus the contact step in the co-simulation
master; the vehicle alone on rigid rails in the vehicle FMU's ``rigid_track`` mode) in steps and
localises every change of its contact state by rolling the system back (state save/restore) and
re-stepping with halved steps until the event is bracketed within the tolerance. Both callers run this
one function with the one contact step of :mod:`contact.interface`, so they cannot disagree.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CoupledSystem", "ContactEvent", "advance"]


class CoupledSystem:
    """What :func:`advance` needs from a co-simulated system (all FMUs plus the contact step).

    ``step(h)`` does one full coupling step from :attr:`time` (read outputs, solve the contact step,
    set loads, doStep every FMU) and returns the contact state per contact (integer array) that
    the step found; ``snapshot()/restore(s)/release(s)`` save and roll back every FMU together.
    """
    time: float = 0.0
    contact_state: np.ndarray

    def step(self, h: float) -> np.ndarray:
        raise NotImplementedError

    def begin_coupling_step(self) -> None:
        """Called by a run loop before each call of :func:`advance` (per-step bookkeeping); no-op here."""

    def snapshot(self):
        raise NotImplementedError

    def restore(self, snap) -> None:
        raise NotImplementedError

    def release(self, snap) -> None:
        raise NotImplementedError


@dataclass
class ContactEvent:
    time: float          # s, midpoint of the bracket
    uncertainty: float   # s, half-width of the bracket
    contact: int         # 0-based contact index
    old_state: int
    new_state: int
    localised: bool = True   # False: found at step resolution after the chattering guard tripped


def advance(system: CoupledSystem, h: float, tolerance: float, max_bisections: int = 12,
            max_localised_events: int = 4):
    """Advance ``system`` by one coupling step ``h``; localise contact-state changes inside it.

    Returns the list of :class:`ContactEvent`. Without a change this costs one snapshot and one
    step. With a change, the system is rolled back and the interval halved: a half-step that keeps
    the old state is accepted, one that changes it is rolled back, until the bracket is shorter than
    ``tolerance`` (or ``max_bisections`` rounds); then the bracketing step is taken, and the rest of
    the interval is advanced the same way (it may hold further events).

    Chattering guard: after ``max_localised_events`` localised changes within one coupling step
    (contacts opening and closing again within microseconds), the rest of the step is taken in one
    piece and its changes are reported with ``localised=False`` and the step as their bracket, so
    that a chattering contact cannot stall the run (Zeno behaviour of the time stepping).
    """
    events = []
    localisations = 0
    t_end = system.time + h
    first = True
    while t_end - system.time > 1e-12 * max(1.0, abs(t_end)):
        # the first attempt is the whole step h itself ((t + h) - t differs from h by round-off)
        dt = h if first else t_end - system.time
        first = False
        old = system.contact_state.copy()
        if localisations >= max_localised_events:
            t0 = system.time
            new = system.step(dt)
            for i in np.flatnonzero(new != old):
                events.append(ContactEvent(t0 + 0.5 * dt, 0.5 * dt, int(i), int(old[i]), int(new[i]), False))
            break
        snap = system.snapshot()
        new = system.step(dt)
        if np.array_equal(new, old):
            system.release(snap)
            continue
        system.restore(snap)
        system.release(snap)
        localisations += 1
        rounds = 0
        while dt > tolerance and rounds < max_bisections:
            rounds += 1
            dt *= 0.5
            snap = system.snapshot()
            new = system.step(dt)
            if np.array_equal(new, old):
                system.release(snap)          # no change yet: accept the half step
            else:
                system.restore(snap)          # changed: roll back, halve again
                system.release(snap)
        t0 = system.time
        new = system.step(min(dt, t_end - system.time))
        for i in np.flatnonzero(new != old):
            events.append(ContactEvent(t0 + 0.5 * dt, 0.5 * dt, int(i), int(old[i]), int(new[i])))
    return events
