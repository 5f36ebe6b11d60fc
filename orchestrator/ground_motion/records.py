"""Readers for single acceleration components: PEER NGA AT2 files and two-column time/acceleration files.

Every reader returns a :class:`ComponentRecord` in SI units (m/s²) and raises
:class:`vbi_common.InputError` naming the file (and line) for anything it cannot read.
"""
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vbi_common import InputError
from orchestrator.ground_motion.processing import G_MPS2

UNIT_TO_MPS2 = {"g": G_MPS2, "m/s2": 1.0, "m/s^2": 1.0, "m/s/s": 1.0, "cm/s2": 0.01, "cm/s^2": 0.01,
                "cm/s/s": 0.01, "gal": 0.01, "mm/s2": 0.001, "mm/s^2": 0.001}
"""Accepted acceleration units and their factor to m/s²."""

VERTICAL_UP = "UP"
VERTICAL_DOWN = "DWN"

_NPTS_DT_NEW = re.compile(r"NPTS\s*=\s*([^\s,]+)[\s,]+DT\s*=\s*([^\s,]+?)\s*(?:SEC|S)?[\s,]*$", re.I)
_NPTS_DT_OLD = re.compile(r"^\s*(\d+)\s+([0-9.Ee+-]+)\s+NPTS\s*,\s*DT", re.I)
_UNITS = re.compile(r"UNITS\s+OF\s+([A-Z/^0-9]+)", re.I)
_VERTICAL_WORDS = {"UP": VERTICAL_UP, "V": VERTICAL_UP, "VER": VERTICAL_UP, "VERT": VERTICAL_UP, "Z": VERTICAL_UP,
                   "DWN": VERTICAL_DOWN, "DN": VERTICAL_DOWN, "DOWN": VERTICAL_DOWN}


@dataclass
class ComponentRecord:
    """One recorded acceleration component on a uniform step.

    ``orientation`` is the sensor's positive direction: a bearing in degrees clockwise from north
    (0 ≤ θ < 360) for a horizontal component, or ``"UP"`` / ``"DWN"`` for a vertical one
    (``DWN``: positive downwards), or ``None`` when neither header nor file name says.
    """

    acc_mps2: np.ndarray
    dt_s: float
    path: str
    orientation: object = None
    description: str = ""
    unit: str = "g"
    header: list = field(default_factory=list)

    @property
    def npts(self):
        return int(self.acc_mps2.size)

    @property
    def is_vertical(self):
        return self.orientation in (VERTICAL_UP, VERTICAL_DOWN)

    @property
    def duration_s(self):
        return (self.npts - 1) * self.dt_s


def _fail(path, line, message):
    where = f"{path}, line {line}" if line else f"{path}"
    raise InputError(f"{where}: {message}")


def _read_lines(path):
    p = Path(path)
    if not p.exists():
        raise InputError(f"{path}: ground-motion file not found")
    if not p.is_file():
        raise InputError(f"{path}: not a file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    if "\x00" in text:
        _fail(path, None, "binary data, not a text ground-motion file")
    return text.splitlines()


def parse_orientation(token):
    """Orientation from a component label: ``"UP"``/``"DWN"`` (and synonyms), or a bearing in degrees
    (``"180"``, ``"000"``, ``"360"`` → 0). Returns ``None`` if the label is neither."""
    t = str(token).strip().upper()
    if t in _VERTICAL_WORDS:
        return _VERTICAL_WORDS[t]
    if re.fullmatch(r"\d{1,3}(?:\.\d*)?", t):
        angle = float(t)
        if angle <= 360.0:
            return angle % 360.0
    return None


def orientation_given(value):
    """A user-given orientation: a bearing in degrees (number or numeric string) or 'UP'/'DWN'."""
    if isinstance(value, str):
        parsed = parse_orientation(value)
    else:
        try:
            parsed = float(value) % 360.0 if math.isfinite(float(value)) else None
        except (TypeError, ValueError):
            parsed = None
    if parsed is None:
        raise InputError(f"orientation must be a bearing in degrees from north or UP/DWN, got {value!r}")
    return parsed


def orientation_from_filename(path):
    """Component orientation from a PEER file name, e.g. ``RSN6_IMPVALL.I_I-ELC180-hor1.AT2`` → 180,
    ``RSN77_SFERN_PULDWN-up.AT2`` → DWN, ``RSN753_LOMAP_CLS-UP.AT2`` → UP; ``None`` if not found.

    PEER appends ``-hor1``/``-hor2``/``-UP`` as a category; the sensor label (``ELC180``, ``PULDWN``)
    precedes it."""
    stem = Path(path).stem.upper()
    category = None
    m = re.search(r"[-_](HOR\d|UP|VER)$", stem)
    if m:
        category = m.group(1)
        stem = stem[: m.start()]
    m = re.search(r"(DWN|DN|UP)$", stem)
    if m:
        return _VERTICAL_WORDS[m.group(1)]
    m = re.search(r"(?<!\d)(\d{3})$", stem)
    if m and float(m.group(1)) <= 360.0:
        return float(m.group(1)) % 360.0
    if category in ("UP", "VER"):
        return VERTICAL_UP
    return None


def _parse_float(path, line_no, token):
    try:
        x = float(token)
    except ValueError:
        _fail(path, line_no, f"not a number: {token[:30]!r}")
    if not math.isfinite(x):
        _fail(path, line_no, f"value is not finite: {token[:30]!r}")
    return x


def read_at2(path):
    """Read a PEER NGA acceleration file (``.AT2``; NGA-West2 and the older NGA format).

    Header: 4 lines. Line 2 ends with the component label (``180``, ``UP``, ``DWN``); line 3 states
    ``UNITS OF G``; line 4 is ``NPTS=  5378, DT=   .0100 SEC`` (comma after DT optional, comma
    after NPTS optional) or the old ``  5378   .0100   NPTS, DT``. Then NPTS values, any number per line.
    """
    lines = _read_lines(path)
    if len(lines) < 4:
        _fail(path, None, f"an AT2 file has a 4-line header, found only {len(lines)} line(s)")
    m = _NPTS_DT_NEW.search(lines[3]) or _NPTS_DT_OLD.search(lines[3])
    if not m:
        _fail(path, 4, f"expected 'NPTS= <n>, DT= <step> SEC', got {lines[3].strip()[:60]!r}")
    try:
        npts = int(m.group(1))
        dt = float(m.group(2))
    except ValueError:
        _fail(path, 4, f"cannot read NPTS and DT from {lines[3].strip()[:60]!r}")
    if npts < 2:
        _fail(path, 4, f"NPTS must be >= 2, got {npts}")
    if not (math.isfinite(dt) and dt > 0.0):
        _fail(path, 4, f"DT must be > 0 s, got {m.group(2)!r}")
    um = _UNITS.search(lines[2])
    unit = um.group(1).lower() if um else None
    if unit is None or unit not in UNIT_TO_MPS2:
        _fail(path, 3, f"expected 'UNITS OF G' (or another acceleration unit), got {lines[2].strip()[:60]!r}")
    values = []
    for line_no, line in enumerate(lines[4:], start=5):
        for token in line.split():
            values.append(_parse_float(path, line_no, token))
        if len(values) > npts:
            _fail(path, line_no, f"more values than NPTS={npts}")
    if len(values) < npts:
        _fail(path, len(lines), f"header says NPTS={npts} but the file holds {len(values)} values")
    label = lines[1].rsplit(",", 1)[-1].strip() if "," in lines[1] else ""
    orientation = parse_orientation(label) if label else None
    if orientation is None:
        orientation = orientation_from_filename(path)
    return ComponentRecord(acc_mps2=np.array(values) * UNIT_TO_MPS2[unit], dt_s=dt, path=str(path),
                           orientation=orientation, description=lines[1].strip(), unit=unit, header=lines[:4])


def read_two_column(path, unit, orientation=None, time_tolerance=1e-3):
    """Read a plain two-column file: time (s) and acceleration in ``unit`` (one of ``UNIT_TO_MPS2``).

    Separators: whitespace, comma or semicolon. Lines starting with ``#``, ``%`` or ``//`` and a
    leading non-numeric header line are skipped. The time step must be uniform (each step within
    ``time_tolerance`` (relative) of the first, allowing for rounded time columns); resample
    non-uniform data beforehand.
    """
    key = str(unit).strip().lower()
    if key not in UNIT_TO_MPS2:
        raise InputError(f"acceleration unit must be one of {sorted(UNIT_TO_MPS2)}, got {unit!r}")
    lines = _read_lines(path)
    t, a = [], []
    header_seen = False
    for line_no, line in enumerate(lines, start=1):
        s = line.strip()
        if not s or s.startswith(("#", "%", "//")):
            continue
        tokens = [x for x in re.split(r"[\s,;]+", s) if x]
        if not tokens:
            continue
        if len(tokens) != 2:
            if not t and not header_seen and not re.match(r"^[-+.\d]", tokens[0]):
                header_seen = True
                continue
            _fail(path, line_no, f"expected two columns (time, acceleration), got {len(tokens)}")
        if not t and not header_seen and not re.match(r"^[-+.\d]", tokens[0]):
            header_seen = True
            continue
        t.append((_parse_float(path, line_no, tokens[0]), line_no))
        a.append(_parse_float(path, line_no, tokens[1]))
    if len(t) < 2:
        _fail(path, None, f"needs at least two data lines, found {len(t)}")
    times = np.array([x for x, _ in t])
    steps = np.diff(times)
    first = steps[0]
    if not first > 0.0:
        _fail(path, t[1][1], "time must increase")
    bad = np.nonzero(np.abs(steps - first) > time_tolerance * first)[0]
    if bad.size:
        k = int(bad[0])
        _fail(path, t[k + 1][1], f"time step {steps[k]:.6g} s differs from the first step {first:.6g} s: "
                                 "the time step must be uniform")
    dt = (times[-1] - times[0]) / (times.size - 1)
    orientation = orientation_from_filename(path) if orientation is None else orientation_given(orientation)
    return ComponentRecord(acc_mps2=np.array(a) * UNIT_TO_MPS2[key], dt_s=float(dt), path=str(path),
                           orientation=orientation, description=Path(path).name, unit=key)


def read_component(path, unit=None, orientation=None):
    """Read one component: ``.AT2`` files by :func:`read_at2`, anything else as two columns in ``unit``."""
    if not Path(path).exists():
        raise InputError(f"{path}: ground-motion file not found")
    if Path(path).suffix.lower() == ".at2":
        rec = read_at2(path)
        if orientation is not None:
            rec.orientation = orientation_given(orientation)
        return rec
    if unit is None:
        raise InputError(f"{path}: a two-column file needs its acceleration unit (one of {sorted(UNIT_TO_MPS2)})")
    return read_two_column(path, unit, orientation)
