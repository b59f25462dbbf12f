"""Crash safety: kill -9 a real recording process mid-episode, restart, and check the store and database agree."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import simdata

from vrdagger.api.app import create_app
from vrdagger.data.models import Episode, Segment
from vrdagger.data.recovery import recover_interrupted, verify
from vrdagger.settings import Settings
from vrdagger.testing.accounts import signed_in

HERE = Path(__file__).parent
CHUNK = 16


def _record_then_kill(
    database_url: str, data_dir: Path, kill_after_step: int, chunk_process: bool = False
) -> tuple[str, int, int]:
    process = subprocess.Popen(
        [
            sys.executable,
            str(HERE / "crash_recorder.py"),
            database_url,
            str(data_dir),
            str(CHUNK),
            *(["process"] if chunk_process else []),
        ],
        stdout=subprocess.PIPE,
        text=True,
        cwd=HERE,
        env={**os.environ, "PYTHONPATH": str(HERE)},
    )
    assert process.stdout is not None  # stdout=PIPE
    last: tuple[str, int, int] | None = None
    try:
        for line in process.stdout:
            episode_id, step, committed = line.split()
            last = episode_id, int(step), int(committed)
            if int(step) >= kill_after_step:
                os.kill(process.pid, signal.SIGKILL)  # kill -9, mid-episode, mid-chunk
                break
    finally:
        process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL
    assert last is not None, "the recorder printed no step"
    return last


@pytest.mark.parametrize("chunk_process", [False, True], ids=["chunk-thread", "chunk-process"])
def test_kill_9_mid_episode_then_restart(tmp_path: Path, database_url: str, database, store, chunk_process):
    episode_id, last_step, committed = _record_then_kill(
        database_url, store.data_dir, kill_after_step=75, chunk_process=chunk_process
    )
    assert store.recording_ids() == [episode_id]
    with database.session() as db:
        assert db.get(Episode, episode_id).status == "recording"

    # restart: the app's startup recovers it
    settings = Settings(data_dir=store.data_dir, database_url=database_url, frontend_dist=tmp_path / "none")
    with signed_in(create_app(settings)) as client:
        body = client.get(f"/api/episodes/{episode_id}").json()
    assert body["status"] == "interrupted"
    n = body["n_steps"]
    # up to the last chunk on disk: at most the buffered steps and the one chunk in flight are lost
    assert committed <= n <= last_step + 1 and n % CHUNK == 0 and n >= last_step + 1 - 2 * CHUNK
    assert store.recording_ids() == []  # nothing left behind in .recording
    reader = store.open(episode_id)
    assert reader.status == "interrupted" and reader.n_steps == n
    for name in reader.fields:
        assert reader.read(name).shape[0] == n, name

    # the same values as the episode being recorded, up to the last chunk
    sim = simdata.Sim()
    states = reader.read("sim_state")
    for step in range(n):
        np.testing.assert_array_equal(states[step], sim.state())
        sim.step(reader.read("joint_targets", step, step + 1)[0])
    np.testing.assert_array_equal(reader.camera("wrist", n - 1, n)[0], simdata.image_at(n - 1, 0))

    with database.session() as db:
        segments = db.query(Segment).filter_by(episode_id=episode_id).order_by(Segment.index).all()
        assert [(s.actor, s.start_step, s.end_step) for s in segments] == [("policy", 0, 20), ("human", 20, n)]
    assert [s["end_step"] for s in reader.meta["segments"]] == [20, n]
    report = verify(store, database)
    assert report.ok and not report.recording, report
    # a second start finds nothing to do
    assert not recover_interrupted(store, database).changed


def test_crash_between_rename_and_commit_is_completed_from_the_store(store, database):
    recorder, _ = simdata.record(store, database, 40, cameras=False, finish=False)
    recorder.writer.close({"status": "finalised", "success": True, "segments": []})  # ... and the process dies
    assert not verify(store, database).ok
    report = recover_interrupted(store, database)
    assert report.completed == [recorder.id]
    with database.session() as db:
        row = db.get(Episode, recorder.id)
        assert (row.status, row.n_steps, row.success) == ("finalised", 40, True)
    assert verify(store, database).ok


def test_orphans_and_dangling_rows_are_cleaned_up(store, database):
    from vrdagger.data.episode_writer import EpisodeWriter

    # a directory whose process died before its row was committed (nothing committed): removed
    writer = EpisodeWriter(store, "a" * 32, {"kind": "demo"})
    writer.abandon()
    # a row whose process died before it created anything: deleted
    with database.session() as db:
        db.add(Episode(id="b" * 32, kind="demo", status="recording"))
    # a live recording in another process's hands (its lock held): left alone
    live, _ = simdata.record(store, database, 5, cameras=False, finish=False)
    report = recover_interrupted(store, database)
    assert report.removed_empty == ["a" * 32] and report.deleted_rows == ["b" * 32] and report.live == [live.id]
    live.finish()
    assert verify(store, database).ok
