"""`vrdagger up` in a subprocess for the fault tests: wait until it serves, talk to it, and find its children."""

from __future__ import annotations

import json
import subprocess
import time
import urllib.request

import psutil


def wait_for_health(port: int, process: subprocess.Popen, timeout_s: float = 60) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=2) as response:
                return json.load(response)
        except OSError:
            assert process.poll() is None, "vrdagger up exited before it served"
            time.sleep(0.2)
    raise AssertionError(f"vrdagger up did not answer on port {port} within {timeout_s} s")


ADMIN_PASSWORD = "fault-tests-admin"  # the first admin's password the tests start `vrdagger up` with


def post_json(port: int, path: str, body: dict, token: str | None = None) -> dict:
    headers = {"content-type": "application/json", **({"authorization": f"Bearer {token}"} if token else {})}
    request = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=json.dumps(body).encode(), headers=headers)
    with urllib.request.urlopen(request, timeout=10) as response:
        return json.load(response)


def sign_in(port: int) -> str:
    """A bearer token of the first admin (ADMIN_PASSWORD in the server's environment)."""
    return post_json(port, "/api/auth/tokens", {"name": "admin", "password": ADMIN_PASSWORD})["token"]


def descendants(pid: int) -> list[psutil.Process]:
    return psutil.Process(pid).children(recursive=True)


def command_of(process: psutil.Process) -> str:
    try:
        return " ".join(process.cmdline())
    except psutil.Error:
        return ""


def wait_until(predicate, timeout_s: float, what: str, poll_s: float = 0.1):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(poll_s)
    raise AssertionError(f"{what}: not within {timeout_s} s")
