"""`vrdagger up` in a subprocess, started as a new user starts it: a fresh DATA_DIR and neither REDIS_URL nor
DATABASE_URL, so it brings its own broker and database."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from vrdagger.testing.services import free_port


def start_up(tmp_path: Path, *options: str) -> tuple[subprocess.Popen[str], int]:
    """`vrdagger up OPTIONS --port P` on a free port P, DATA_DIR under `tmp_path` (stdout and stderr together,
    as text, in a pipe): (the process, P)."""
    port = free_port()
    env = {**os.environ, "DATA_DIR": str(tmp_path / "var" / "data")}
    env.pop("REDIS_URL", None)
    env.pop("DATABASE_URL", None)
    process = subprocess.Popen(
        [sys.executable, "-m", "vrdagger.cli", "up", *options, "--port", str(port)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    return process, port
