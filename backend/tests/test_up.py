"""`vrdagger up` as a new user runs it: API, page and a Celery worker; Ctrl-C stops every child process."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest
from up_process import start_up


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-eo", "pid=,ppid="], capture_output=True, text=True).stdout
    pairs = [tuple(map(int, line.split())) for line in out.splitlines() if line.strip()]
    found, frontier = [], [pid]
    while frontier:
        parent = frontier.pop()
        kids = [child for child, ppid in pairs if ppid == parent]
        found += kids
        frontier += kids
    return found


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.exists() and stat.read_text().split()[2] == "Z")


@pytest.mark.slow  # the whole app in a subprocess
def test_up_serves_health_and_ctrl_c_stops_everything(tmp_path: Path):
    process, port = start_up(tmp_path)
    try:
        deadline, health = time.monotonic() + 60, None
        while time.monotonic() < deadline and health is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=2) as response:
                    health = json.load(response)
            except OSError:
                time.sleep(0.3)
        assert health is not None, "the API never answered"
        assert health["status"] == "ok" and health["broker"] == "sqla+sqlite"
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not _children(process.pid):
            time.sleep(0.2)
        children = _children(process.pid)
        commands = [Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ") for pid in children]
        assert any(b"celery -A vrdagger_worker.app worker" in command for command in commands), commands
    finally:
        process.send_signal(signal.SIGINT)  # what Ctrl-C sends
        output, _ = process.communicate(timeout=60)
    assert process.returncode in (0, 1, -signal.SIGINT), output
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(_alive(pid) for pid in children):
        time.sleep(0.2)
    assert not [pid for pid in children if _alive(pid)], output
