"""Command-line tools end with one line and exit code 1, never a traceback: on a database or a server that is
not there, on a refused or lost session, on bad input; and a stream file's own rate_hz is what
`vrdagger client` streams at unless --rate says otherwise."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from up_process import start_up
from up_server import ADMIN_PASSWORD, post_json, sign_in, wait_for_health

from vrdagger.testing.services import free_port

NOWHERE_DB = "postgresql+psycopg://postgres@127.0.0.1:{port}/nowhere"


def _vrdagger(*args: str, env: dict | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "vrdagger.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def _assert_one_line_error(done: subprocess.CompletedProcess[str], *expected: str) -> None:
    assert done.returncode == 1, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    for text in expected:
        assert text in lines[0], lines[0]


@pytest.mark.parametrize(
    "args",
    [("dataset", "stats"), ("up", "--no-worker")],  # the dataset commands share one opening; `db upgrade`: test_cli
)
def test_an_unreachable_database_is_one_line(tmp_path: Path, args: tuple[str, ...]):
    env = {"DATA_DIR": str(tmp_path / "data"), "DATABASE_URL": NOWHERE_DB.format(port=free_port())}
    _assert_one_line_error(_vrdagger(*args, env=env), "postgresql", "connection failed")


def test_client_on_a_server_that_is_not_there_is_one_line():
    url = f"ws://127.0.0.1:{free_port()}/ws/sessions/abc"
    _assert_one_line_error(_vrdagger("client", url, "--seconds", "1"), f"cannot stream to {url}")


def test_client_refuses_a_bad_rate_in_the_stream_file_in_one_line(tmp_path: Path):
    path = tmp_path / "stream.json"
    path.write_text(json.dumps({"joints": np.zeros((2, 25, 7)).tolist(), "rate_hz": -5}))
    done = _vrdagger("client", "ws://127.0.0.1:1/ws/sessions/x", "--stream", str(path))
    _assert_one_line_error(done, "'rate_hz' must be a positive number")


@pytest.fixture(scope="module")
def served(tmp_path_factory) -> Iterator[tuple[int, str]]:
    """One `vrdagger up --no-worker` for the tests that need a live session: (port, a bearer token)."""
    tmp_path = tmp_path_factory.mktemp("up")
    os.environ["ADMIN_PASSWORD"] = ADMIN_PASSWORD
    try:
        process, port = start_up(tmp_path, "--no-worker")
    finally:
        del os.environ["ADMIN_PASSWORD"]
    try:
        wait_for_health(port, process)
        yield port, sign_in(port)
    finally:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=60)


@pytest.mark.slow  # the app in a subprocess
def test_client_without_a_valid_token_is_refused_in_one_line(served: tuple[int, str]):
    port, token = served
    session = post_json(port, "/api/sessions", {"task": "valve"}, token)
    url = f"ws://127.0.0.1:{port}{session['websocket']}"
    done = _vrdagger("client", url, "--seconds", "1", "--token", "not-a-token")
    _assert_one_line_error(done, "the server refused the session (code 4401")


@pytest.mark.slow  # the app in a subprocess
def test_the_stream_files_rate_wins_over_the_default(tmp_path: Path, served: tuple[int, str]):
    port, token = served
    session = post_json(port, "/api/sessions", {"task": "valve"}, token)
    url = f"ws://127.0.0.1:{port}{session['websocket']}"
    path = tmp_path / "slow.npz"
    np.savez(path, joints=np.zeros((30, 25, 7), np.float32), tracked=np.zeros(30, bool), rate_hz=30.0)
    done = _vrdagger("client", url, "--stream", str(path), "--seconds", "2", "--token", token)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["frames_sent"] == 60 and 25 <= summary["rate_hz"] <= 31, summary  # 30 Hz, not 90
