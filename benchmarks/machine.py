"""What machine a benchmark ran on (the scripts in this folder import it; each writes it into its JSON)."""

from __future__ import annotations

import platform


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (the architecture name where there is none)."""
    try:
        with open("/proc/cpuinfo") as handle:
            return next(
                (line.split(":", 1)[1].strip() for line in handle if line.startswith("model name")), platform.machine()
            )
    except OSError:
        return platform.machine()
