"""Vehicle parameter files (TOML or JSON): masses, inertias, geometry and suspension data, validated.

A vehicle file has the tables ``[vehicle]`` (name, source, assumptions), ``[carbody]``, ``[bogie]``
(mass kg, inertia [Ixx, Iyy, Izz] kg·m² about the principal body axes), ``[wheelset]`` (plus
``nominal_rolling_radius`` m), ``[geometry]`` (half bogie spacing, half wheelbase, lateral
semi-spacings of the primary and secondary springs, heights above the rail plane of the primary spring
plane, the bogie CG, the secondary spring plane and the car-body CG) and ``[primary]`` (per axlebox) /
``[secondary]`` (per side and bogie) with ``kx, ky, kz`` (N/m), ``cx, cy, cz`` (N·s/m) and, secondary
only, ``anti_roll_stiffness`` (N·m/rad per bogie), and ``[lateral_bump_stop]`` (one stop between the car
body and each bogie, at the bogie centre in the secondary spring plane): ``free_play`` (m, the lateral
clearance on either side), ``stiffness`` (N/m) and ``cubic_stiffness`` (N/m³) of the progressive law

    F(d) = sign(d) (k1 e + k3 e³),   e = max(|d| - free_play, 0),

d the lateral deflection of the car body relative to the bogie at the stop. Shipped sets:
``data/crh380a.toml`` (default) and ``data/manchester_benchmark_1.toml``.
"""
from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from vbi_common import InputError, require_in_range, require_non_negative, require_positive

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_VEHICLE_FILE = DATA_DIR / "crh380a.toml"
SHIPPED_VEHICLES = {"crh380a": DATA_DIR / "crh380a.toml",
                    "manchester_benchmark_1": DATA_DIR / "manchester_benchmark_1.toml"}


@dataclass(frozen=True)
class RigidBodyData:
    mass: float                  # kg
    inertia: tuple               # (Ixx, Iyy, Izz) kg·m² about the CG, principal axes


@dataclass(frozen=True)
class SuspensionData:
    kx: float
    ky: float
    kz: float
    cx: float
    cy: float
    cz: float
    anti_roll_stiffness: float = 0.0   # N·m/rad per bogie (secondary only)


@dataclass(frozen=True)
class BumpStopData:
    """Lateral bump stop car body - bogie: free play, then F = k1 e + k3 e³ (e beyond the play), odd."""
    free_play: float             # m, clearance on either side
    stiffness: float             # N/m, k1 (slope at first contact)
    cubic_stiffness: float       # N/m³, k3 (progressive part)

    def force(self, d):
        """Force magnitude with the sign of the deflection d (m): sign(d) (k1 e + k3 e³), zero in the play."""
        e = max(abs(d) - self.free_play, 0.0)
        return math.copysign(self.stiffness * e + self.cubic_stiffness * e ** 3, d) if e > 0.0 else 0.0

    def tangent_stiffness(self, d):
        """dF/dd (N/m): 0 in the play, k1 + 3 k3 e² beyond."""
        e = abs(d) - self.free_play
        return self.stiffness + 3.0 * self.cubic_stiffness * e * e if e > 0.0 else 0.0

    def deflection(self, force):
        """Inverse law: the deflection |d| at which the stop carries |force| (N), for checks and docs."""
        f = abs(float(force))
        if f == 0.0:
            return 0.0
        lo, hi = 0.0, 1.0
        while self.stiffness * hi + self.cubic_stiffness * hi ** 3 < f:
            hi *= 2.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.stiffness * mid + self.cubic_stiffness * mid ** 3 < f:
                lo = mid
            else:
                hi = mid
        return self.free_play + 0.5 * (lo + hi)


@dataclass(frozen=True)
class VehicleParameters:
    name: str
    carbody: RigidBodyData
    bogie: RigidBodyData
    wheelset: RigidBodyData
    nominal_rolling_radius: float
    half_bogie_spacing: float
    half_wheelbase: float
    primary_half_lateral_spacing: float
    secondary_half_lateral_spacing: float
    primary_height: float
    bogie_cg_height: float
    secondary_height: float
    carbody_cg_height: float
    primary: SuspensionData
    secondary: SuspensionData
    lateral_bump_stop: BumpStopData
    source: str = ""
    assumptions: tuple = field(default_factory=tuple)

    @property
    def total_mass(self):
        return self.carbody.mass + 2 * self.bogie.mass + 4 * self.wheelset.mass


def _get(table, key, where):
    if not isinstance(table, dict) or key not in table:
        raise InputError(f"vehicle file: missing field '{where}.{key}'")
    return table[key]


def _section(data, name):
    if name not in data or not isinstance(data[name], dict):
        raise InputError(f"vehicle file: missing table '[{name}]'")
    return data[name]


def _body(data, name):
    t = _section(data, name)
    mass = require_positive(f"{name}.mass", _get(t, "mass", name), "kg")
    inertia = _get(t, "inertia", name)
    if not isinstance(inertia, (list, tuple)) or len(inertia) != 3:
        raise InputError(f"vehicle file: '{name}.inertia' must be [Ixx, Iyy, Izz] in kg m^2, got {inertia!r}")
    inertia = tuple(require_positive(f"{name}.inertia[{i}]", v, "kg m^2") for i, v in enumerate(inertia))
    return RigidBodyData(mass, inertia)


def _suspension(data, name, with_anti_roll):
    t = _section(data, name)
    vals = {}
    for key, unit in (("kx", "N/m"), ("ky", "N/m"), ("kz", "N/m"),
                      ("cx", "N s/m"), ("cy", "N s/m"), ("cz", "N s/m")):
        vals[key] = require_non_negative(f"{name}.{key}", _get(t, key, name), unit)
    for key in ("kx", "ky", "kz"):
        if vals[key] == 0.0:
            raise InputError(f"{name}.{key} must be > 0 N/m (a suspension without stiffness leaves a body unsupported)")
    if with_anti_roll:
        vals["anti_roll_stiffness"] = require_non_negative(
            f"{name}.anti_roll_stiffness", t.get("anti_roll_stiffness", 0.0), "N m/rad")
    return SuspensionData(**vals)


MAX_BUMP_STOP_FREE_PLAY = 0.2    # m: beyond this the stop would never act on a standard-gauge vehicle


def _bump_stop(data):
    name = "lateral_bump_stop"
    t = _section(data, name)
    play = require_in_range(f"{name}.free_play", _get(t, "free_play", name), 0.0, MAX_BUMP_STOP_FREE_PLAY, unit="m")
    k1 = require_non_negative(f"{name}.stiffness", _get(t, "stiffness", name), "N/m")
    k3 = require_non_negative(f"{name}.cubic_stiffness", _get(t, "cubic_stiffness", name), "N/m^3")
    if k1 == 0.0 and k3 == 0.0:
        raise InputError(f"{name}.stiffness and {name}.cubic_stiffness: at least one must be > 0 "
                         "(a stop without stiffness does not stop)")
    return BumpStopData(play, k1, k3)


def parse_vehicle(data: dict) -> VehicleParameters:
    """Validate a parsed vehicle file; raise :class:`InputError` naming the first bad field."""
    meta = data.get("vehicle", {})
    geo = _section(data, "geometry")
    ws = _section(data, "wheelset")
    g = {k: require_positive(f"geometry.{k}", _get(geo, k, "geometry"), "m") for k in (
        "half_bogie_spacing", "half_wheelbase", "primary_half_lateral_spacing",
        "secondary_half_lateral_spacing", "primary_height", "bogie_cg_height", "secondary_height",
        "carbody_cg_height")}
    r0 = require_positive("wheelset.nominal_rolling_radius", _get(ws, "nominal_rolling_radius", "wheelset"), "m")
    if g["half_wheelbase"] >= g["half_bogie_spacing"]:
        raise InputError("geometry.half_wheelbase must be smaller than geometry.half_bogie_spacing")
    if not (g["carbody_cg_height"] > g["secondary_height"] > 0):
        raise InputError("geometry.carbody_cg_height must lie above geometry.secondary_height")
    return VehicleParameters(
        name=str(meta.get("name", "unnamed vehicle")), source=str(meta.get("source", "")),
        assumptions=tuple(str(a) for a in meta.get("assumptions", [])),
        carbody=_body(data, "carbody"), bogie=_body(data, "bogie"), wheelset=_body(data, "wheelset"),
        nominal_rolling_radius=r0, **g,
        primary=_suspension(data, "primary", False), secondary=_suspension(data, "secondary", True),
        lateral_bump_stop=_bump_stop(data))


def load_vehicle(path=None) -> VehicleParameters:
    """Read a vehicle file (``.toml`` or ``.json``); ``None``/empty = the shipped CRH380A-type coach.

    A bare shipped name (``crh380a``, ``manchester_benchmark_1``) also works.
    """
    if path is None or str(path).strip() == "":
        path = DEFAULT_VEHICLE_FILE
    elif str(path) in SHIPPED_VEHICLES:
        path = SHIPPED_VEHICLES[str(path)]
    path = Path(path)
    if not path.is_file():
        raise InputError(f"vehicle_file: no such file '{path}' (shipped: {', '.join(SHIPPED_VEHICLES)})")
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"vehicle_file: cannot parse '{path}': {exc}") from None
    return parse_vehicle(data)
