"""Small pieces every package of the project shares: the input-error and plausibility-warning types and
range checks.

Kept free of numpy-heavy code so that each FMU can bundle it; only :mod:`vbi_common.fmu_facade`
(the facades' shared part) imports pythonfmu, and the numerical cores never import that module.
"""
from vbi_common.errors import InputError, PlausibilityWarning
from vbi_common.checks import require_positive, require_non_negative, require_in_range, require_finite

__all__ = ["InputError", "PlausibilityWarning", "require_positive", "require_non_negative", "require_in_range", "require_finite"]
