"""Build a ground motion from a scenario's dictionary (the master's entry point).

Plausibility (:class:`vbi_common.PlausibilityWarning`, the processing goes on): a processed
component with a PGA beyond :data:`PLAUSIBLE_PGA_G`, and a resampling that removes more than
:data:`RESAMPLING_MAX_ARIAS_LOSS` of the record's Arias intensity or :data:`RESAMPLING_MAX_PGA_LOSS`
of its PGA (the new Nyquist frequency lies inside the record's content).
"""
import warnings
from pathlib import Path

import numpy as np

from vbi_common import InputError, PlausibilityWarning
from orchestrator.ground_motion.processing import G_MPS2
from orchestrator.ground_motion.motion import GroundMotion, load_record_set
from orchestrator.ground_motion.synthetic import synthetic_ground_motion

_SOURCE_KEYS = {
    "synthetic": {"seed", "duration_s", "pga_g", "peak_time_s", "end_envelope", "kappa_s", "synthetic_dt_s"},
    "records": {"h1", "h2", "v", "azimuth_deg", "h1_orientation_deg", "h2_orientation_deg",
                "vertical_orientation", "unit", "align"},
    "csv": {"file"},
}
PLAUSIBLE_PGA_G = 3.0
"""A processed component above this PGA (g) draws a warning (the strongest records reach a few g)."""
RESAMPLING_MAX_ARIAS_LOSS = 0.05
RESAMPLING_MAX_PGA_LOSS = 0.10

_PROCESSING_KEYS = {"baseline", "filter", "dt_s", "scale_pga_g", "scale_component", "scale_factor",
                    "pad_before_s", "pad_after_s", "name"}


def from_config(config, base_dir="."):
    """GroundMotion from a dict (e.g. a scenario's ``ground_motion`` table).

    ``source``: 'synthetic' (default; keys ``seed``, ``duration_s``, ``pga_g`` {x, y, z},
    ``peak_time_s``, ``end_envelope``, ``kappa_s``, ``synthetic_dt_s``), 'records' (``h1``, ``h2``,
    ``v`` paths relative to ``base_dir``, ``azimuth_deg``, optional ``h1_orientation_deg``,
    ``h2_orientation_deg``, ``vertical_orientation``, ``unit`` for two-column files, ``align``) or
    'csv' (``file``: an FMPy input CSV). Processing, applied in this order:
    ``baseline`` ({'method': 'displacement'|'acceleration', 'degree': n}), ``filter``
    ({'low_hz', 'high_hz', 'order'}), ``dt_s`` (resample), ``scale_factor`` or
    ``scale_pga_g`` (with ``scale_component`` 'max'|'horizontal'|'x'|'y'|'z'), ``pad_before_s``,
    ``pad_after_s``. Unknown keys are an error.

    Example: ``{"source": "synthetic", "seed": 3, "dt_s": 0.001}``.
    """
    if not isinstance(config, dict):
        raise InputError(f"ground_motion must be a table/dict, got {type(config).__name__}")
    cfg = dict(config)
    source = cfg.pop("source", "synthetic")
    if source not in _SOURCE_KEYS:
        raise InputError(f"ground_motion.source must be one of {sorted(_SOURCE_KEYS)}, got {source!r}")
    unknown = set(cfg) - _SOURCE_KEYS[source] - _PROCESSING_KEYS
    if unknown:
        raise InputError(f"ground_motion: unknown key(s) {sorted(unknown)} for source {source!r}; allowed: "
                         f"{sorted(_SOURCE_KEYS[source] | _PROCESSING_KEYS)}")
    base = Path(base_dir)

    def path_of(key):
        if key not in cfg:
            raise InputError(f"ground_motion.{key} is required for source {source!r}")
        p = Path(cfg[key])
        return p if p.is_absolute() else base / p

    name = cfg.get("name")
    if source == "synthetic":
        kwargs = {k: cfg[k] for k in ("seed", "duration_s", "pga_g", "peak_time_s", "end_envelope", "kappa_s")
                  if k in cfg}
        if "synthetic_dt_s" in cfg:
            kwargs["dt_s"] = cfg["synthetic_dt_s"]
        gm = synthetic_ground_motion(name=name, **kwargs)
    elif source == "records":
        gm = load_record_set(path_of("h1"), path_of("h2"), path_of("v"), azimuth_deg=cfg.get("azimuth_deg", 0.0),
                             h1_orientation_deg=cfg.get("h1_orientation_deg"),
                             h2_orientation_deg=cfg.get("h2_orientation_deg"),
                             vertical_orientation=cfg.get("vertical_orientation"), unit=cfg.get("unit"),
                             align=cfg.get("align", "error"), name=name)
    else:
        gm = GroundMotion.from_fmpy_csv(path_of("file"), name=name)
    return process(gm, cfg)


def process(gm, cfg):
    """Apply the processing keys of :func:`from_config` (same order) to a GroundMotion."""
    baseline = cfg.get("baseline")
    if baseline:
        if not isinstance(baseline, dict):
            raise InputError("ground_motion.baseline must be a table {method, degree}")
        gm = gm.baseline_corrected(baseline.get("method", "displacement"), baseline.get("degree"))
    filt = cfg.get("filter")
    if filt:
        if not isinstance(filt, dict) or set(filt) - {"low_hz", "high_hz", "order"}:
            raise InputError("ground_motion.filter must be a table with keys low_hz, high_hz, order")
        gm = gm.filtered(filt.get("low_hz"), filt.get("high_hz"), filt.get("order", 4))
    if cfg.get("dt_s") is not None:
        before = gm
        gm = gm.resampled(cfg["dt_s"])
        check_resampling(before, gm)
    if cfg.get("scale_factor") is not None and cfg.get("scale_pga_g") is not None:
        raise InputError("ground_motion: give scale_factor or scale_pga_g, not both")
    if cfg.get("scale_factor") is not None:
        gm = gm.scaled(cfg["scale_factor"])
    if cfg.get("scale_pga_g") is not None:
        gm = gm.scaled_to_pga(cfg["scale_pga_g"], cfg.get("scale_component", "max"))
    if cfg.get("pad_before_s") or cfg.get("pad_after_s"):
        gm = gm.padded(cfg.get("pad_before_s", 0.0), cfg.get("pad_after_s", 0.0))
    check_pga(gm)
    return gm


def _content_frequency_hz(gm, fraction=0.99):
    """Frequency below which ``fraction`` of the record's spectral energy (all three axes) lies."""
    power = (np.abs(np.fft.rfft(gm.acceleration, axis=1)) ** 2).sum(axis=0)
    freq = np.fft.rfftfreq(gm.n_samples, gm.dt_s)
    cumulative = np.cumsum(power)
    if cumulative[-1] <= 0:
        return 0.0
    return float(freq[min(np.searchsorted(cumulative, fraction * cumulative[-1]), freq.size - 1)])


def check_resampling(before, after):
    """Warn when resampling ``before`` to ``after`` removed much of the record (see the module)."""
    energy_before = float(np.sum(before.acceleration ** 2) * before.dt_s)
    if energy_before <= 0:
        return
    arias_loss = 1.0 - float(np.sum(after.acceleration ** 2) * after.dt_s) / energy_before
    pga_before = float(np.max(np.abs(before.acceleration)))
    pga_loss = 1.0 - float(np.max(np.abs(after.acceleration))) / pga_before
    if arias_loss > RESAMPLING_MAX_ARIAS_LOSS or pga_loss > RESAMPLING_MAX_PGA_LOSS:
        content = _content_frequency_hz(before)
        hint = f"; a step of at most {0.5 / content:.3g} s keeps it" if content > 0 else ""
        warnings.warn(
            f"ground motion {before.name}: resampling from dt = {before.dt_s:g} s to {after.dt_s:g} s (Nyquist "
            f"{0.5 / after.dt_s:.3g} Hz) removes {100 * max(arias_loss, 0):.0f} % of the Arias intensity and "
            f"{100 * max(pga_loss, 0):.0f} % of the PGA: 99 % of the record's energy lies below {content:.3g} Hz"
            + hint, PlausibilityWarning, stacklevel=3)


def check_pga(gm):
    """Warn when a component's PGA exceeds :data:`PLAUSIBLE_PGA_G`."""
    pga = np.max(np.abs(gm.acceleration), axis=1) / G_MPS2
    worst = int(np.argmax(pga))
    if pga[worst] > PLAUSIBLE_PGA_G * (1.0 + 1e-6):        # a record scaled to exactly 3 g passes
        warnings.warn(
            f"ground motion {gm.name}: PGA {pga[worst]:.4g} g on {'xyz'[worst]} after processing, beyond "
            f"~{PLAUSIBLE_PGA_G:g} g (implausible for an earthquake): check the scaling (scale_pga_g / --scale-pga, "
            "scale_factor / --scale-factor) and the record's unit", PlausibilityWarning, stacklevel=3)
