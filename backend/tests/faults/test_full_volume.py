"""The data volume fills up during a recording (DATA_DIR on a 400 KiB tmpfs): the chunk that does not fit fails,
recording stops (the STATE frames say so) while the session goes on, and the server's log names the cause. What
was committed before stays on disk: once there is room again, the next start salvages it as an interrupted,
readable episode, and the database (kept elsewhere) and the store agree."""

from __future__ import annotations

import asyncio
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from agreement import assert_store_and_database_agree
from up_server import ADMIN_PASSWORD, post_json, sign_in, wait_for_health

from vrdagger.live.client import stream
from vrdagger.policy.jobs.place import DataPlace
from vrdagger.protocol.frames import Button
from vrdagger.testing.services import free_port

pytestmark = pytest.mark.skipif(
    os.geteuid() != 0 or shutil.which("mount") is None, reason="mounting a small tmpfs needs root"
)


def _up(place: DataPlace, log: Path) -> tuple[subprocess.Popen, int]:
    port = free_port()
    env = {
        **os.environ,
        "DATA_DIR": str(place.data_dir),
        "DATABASE_URL": place.database_url,
        "ADMIN_PASSWORD": ADMIN_PASSWORD,
    }
    env.pop("REDIS_URL", None)
    command = [sys.executable, "-m", "vrdagger.cli", "up", "--no-worker", "--port", str(port)]
    return subprocess.Popen(command, env=env, stdout=log.open("ab"), stderr=subprocess.STDOUT), port


def _stop(process: subprocess.Popen) -> None:
    process.send_signal(signal.SIGINT)
    try:
        process.wait(60)
    except subprocess.TimeoutExpired:
        process.kill()


@pytest.mark.slow  # the app in a subprocess, twice (~40 s)
def test_a_full_volume_stops_the_recording_and_keeps_what_was_written(tmp_path: Path):
    volume = tmp_path / "volume"
    volume.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(volume)], check=True)
    place = DataPlace(volume / "data", f"sqlite:///{tmp_path / 'vrdagger.db'}")  # the database has room
    log = tmp_path / "up.log"
    try:
        up, port = _up(place, log)
        try:
            wait_for_health(port, up)
            token = sign_in(port)
            session = post_json(port, "/api/sessions", {"task": "valve"}, token)
            url = f"ws://127.0.0.1:{port}{session['websocket']}"
            summary = asyncio.run(stream(url, "expert", 15.0, buttons=int(Button.RECORD), token=token))
        finally:
            _stop(up)
        assert shutil.disk_usage(volume).free < 16 * 1024, "the volume never filled up"
        # recording stopped part way while the session went on: STATE frames kept coming, no longer recording
        assert 0 < summary["recording"] < 0.5 * summary["states"], summary
        assert summary["states"] > 0.8 * 15 * 50, summary
        text = log.read_text()
        assert "recording failed" in text and "No space left on device" in text, text[-3000:]
        # room again (what an operator does first), then the next start salvages the committed chunks
        subprocess.run(["mount", "-o", "remount,size=4m", str(volume)], check=True)
        again, port = _up(place, log)
        try:
            wait_for_health(port, again)
        finally:
            _stop(again)
        rows = [row for row in assert_store_and_database_agree(place) if row.n_steps]
        (episode,) = rows
        assert episode.status == "interrupted" and 0 < episode.n_steps < summary["recording"] + 1, episode
        reader = place.store.open(episode.id)
        assert reader.read("sim_state", 0, episode.n_steps).shape[0] == episode.n_steps
    finally:
        subprocess.run(["umount", "-l", str(volume)], check=False)
