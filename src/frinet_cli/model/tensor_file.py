"""Reading a torch file that must hold tensors and plain data only.

The only place a torch file is unpickled: checkpoints (:mod:`frinet_cli.checkpoints`) and backbone
weights (:func:`frinet_cli.model.backbone.load_backbone_weights`) both come through here, so it sits
below both of them.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import torch

from frinet_cli.errors import ConfigError

_BLOCKED_GLOBAL = re.compile(r"GLOBAL ([\w.]+)", re.IGNORECASE)


def load_tensors(path: str | Path, what: str = "torch file") -> object:
    """``torch.load(weights_only=True)`` on the CPU, its failures as one-line ConfigErrors."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} does not exist" if not path.exists() else f"{what} is not a file", path)
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        blocked = _BLOCKED_GLOBAL.search(str(exc))
        if blocked:
            raise ConfigError(f"refused to load: the file holds more than tensors and plain data "
                              f"({blocked.group(1)[:60]})", path) from None
        raise ConfigError(f"not a readable {what} (corrupt, truncated or another format)", path) from None
    except Exception:  # a corrupt or foreign file fails in many ways inside the unpickler
        raise ConfigError(f"not a readable {what} (corrupt, truncated or another format)", path) from None
