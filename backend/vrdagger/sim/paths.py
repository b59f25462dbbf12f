"""Where the asset files live: `<repo>/assets`, or `$VRDAGGER_ASSETS` when set (an installed package)."""

from __future__ import annotations

import os
from pathlib import Path


def assets_dir() -> Path:
    override = os.environ.get("VRDAGGER_ASSETS")
    if override:
        return Path(override)
    # backend/vrdagger/sim/paths.py -> repository root
    return Path(__file__).resolve().parents[3] / "assets"


def embodiments_dir() -> Path:
    return assets_dir() / "embodiments"


def tasks_dir() -> Path:
    return assets_dir() / "tasks"
