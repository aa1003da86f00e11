"""Named choices that the commands offer and the library takes, importable without the heavy packages (the
CLI builds its options from them before anything runs)."""

from __future__ import annotations

from enum import Enum


class FitMode(str, Enum):
    """Where the plan's rooms come from."""

    evidence = "evidence"  # the network's rooms fitted to the scan's walls: the product default
    none = "none"  # FRI-Net alone, the paper's method, unchanged
    cells = "cells"  # the rooms the scan's walls alone enclose (no network): the scan-only baseline


class EvidenceSource(str, Enum):
    """What the fitting fits to."""

    auto = "auto"  # the scan's evidence where the input has it, else the walls the images show
    image = "image"  # the walls the density and height images show, even where the scan's evidence exists
