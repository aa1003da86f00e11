"""Output units: plans stay in metres inside frinet and are scaled only here, at the writer's edge.

A CAD user who overlays the plan on a millimetre scan asks for ``--out-units mm``; every writer then
writes coordinates in that unit and says so in the format's own way (DXF ``$INSUNITS``, the GeoJSON
``frinet.units`` member, the SVG description), and the GeoJSON reader scales them back to metres.
"""

from __future__ import annotations

import numpy as np

from frinet_cli.errors import FormatError, UsageError

# Units per metre. Metric factors are exact integers, so metres -> mm -> metres loses nothing visible.
UNITS_PER_METRE = {"m": 1.0, "cm": 100.0, "mm": 1000.0, "ft": 1 / 0.3048, "in": 1 / 0.0254}
OUT_UNITS = tuple(UNITS_PER_METRE)
DEFAULT_OUT_UNITS = "m"
DXF_INSUNITS = {"m": 6, "cm": 5, "mm": 4, "ft": 2, "in": 1}
UNIT_NAMES = {"m": "metres", "cm": "centimetres", "mm": "millimetres", "ft": "feet", "in": "inches"}


def check_out_units(units: str) -> str:
    """``units`` if a writer can write it, else a usage error listing the choices."""
    if units not in UNITS_PER_METRE:
        raise UsageError(f"--out-units must be one of {', '.join(OUT_UNITS)}, got {units!r}")
    return units


def from_metres(values, units: str) -> np.ndarray:
    """Metres (any array shape) in ``units``."""
    return np.asarray(values, dtype=np.float64) * UNITS_PER_METRE[check_out_units(units)]


def to_metres(values, units: str) -> np.ndarray:
    """Values in ``units`` back in metres."""
    return np.asarray(values, dtype=np.float64) / UNITS_PER_METRE[units]


def read_units(value, path=None) -> str:
    """The units a plan file names, checked: an unknown unit is a format error naming the file."""
    if not isinstance(value, str) or value not in UNITS_PER_METRE:
        raise FormatError(f"unknown plan units {str(value)[:20]!r} (frinet writes {', '.join(OUT_UNITS)})", path)
    return value
