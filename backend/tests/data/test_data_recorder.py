"""Recording: what goes in comes back, segments and labels, discard and undo, the shared clock."""

from __future__ import annotations

import json

import numpy as np
import pytest
import simdata

from vrdagger.data.models import Episode, Segment
from vrdagger.data.recovery import verify


@pytest.mark.parametrize("chunk_process", [False, True], ids=["chunk-thread", "chunk-process"])
def test_round_trip_of_every_field(store, database, chunk_process):
    recorder, expected = simdata.record(store, database, 70, human_from=40, chunk_steps=16, chunk_process=chunk_process)
    reader = store.open(recorder.id)
    assert reader.status == "finalised" and reader.n_steps == 70
    np.testing.assert_array_equal(reader.read("sim_state"), expected["sim_state"])
    np.testing.assert_array_equal(reader.read("joint_targets"), expected["joint_targets"])
    np.testing.assert_array_equal(reader.read("ee_delta"), expected["ee_delta"])
    np.testing.assert_array_equal(reader.read("proprio"), expected["proprio"])
    np.testing.assert_array_equal(reader.read("sim_time"), expected["sim_time"])
    np.testing.assert_allclose(reader.read("t"), expected["t"], atol=1e-9)
    np.testing.assert_array_equal(reader.read("keypoints"), expected["keypoints"])
    np.testing.assert_array_equal(reader.read("keypoints_valid"), np.arange(70) >= 40)
    np.testing.assert_array_equal(reader.camera("wrist"), expected["wrist"])
    np.testing.assert_array_equal(reader.camera("external"), expected["external"])
    assert reader.modes()[:40] == ["policy"] * 40 and reader.modes()[40:] == ["human"] * 30
    assert reader.meta["sim_state_spec"] == simdata.STATE_SPEC and reader.meta["model_xml"] == simdata.MJCF
    assert reader.read("sim_state").dtype == np.float64
    with database.session() as db:
        row = db.get(Episode, recorder.id)
        assert (row.status, row.n_steps, row.success, row.cameras) == ("finalised", 70, True, ["external", "wrist"])
        segments = [(s.index, s.actor, s.label, s.start_step, s.end_step, s.takeover_step) for s in row.segments]
    assert segments == [(0, "policy", "attempt", 0, 40, None), (1, "human", "correction", 40, 70, 40)]
    np.testing.assert_array_equal(reader.read("segment"), (np.arange(70) >= 40).astype(np.int16))
    assert verify(store, database).ok


def test_sim_state_restores_the_simulation_exactly(store, database):
    """The recorded state at step k, restored, reproduces the recorded state at k+1 (takeover and replay)."""
    import mujoco

    recorder, expected = simdata.record(store, database, 20, cameras=False)
    states = store.open(recorder.id).read("sim_state")
    targets = store.open(recorder.id).read("joint_targets")
    sim = simdata.Sim()
    mujoco.mj_setState(sim.model, sim.data, states[10], simdata.STATE_SPEC)
    sim.step(targets[10])
    np.testing.assert_array_equal(sim.state(), states[11])


def test_bad_steps_are_refused_and_lose_nothing(store, database):
    recorder, _ = simdata.record(store, database, 5, cameras=False, finish=False)
    step = simdata.StepRecord(
        sim_time=0.0, proprio=np.zeros(4), joint_targets=np.zeros(3), ee_delta=np.zeros(9), sim_state=np.zeros(10)
    )
    with pytest.raises(Exception, match="shape"):
        recorder.append(step)
    with pytest.raises(Exception, match="unknown mode"):
        recorder.append(
            simdata.StepRecord(
                sim_time=0.0,
                proprio=np.zeros(4),
                joint_targets=np.zeros(2),
                ee_delta=np.zeros(9),
                sim_state=np.zeros(10),
                mode="dancing",
            )
        )
    with pytest.raises(ValueError, match="unknown actor"):
        recorder.add_segment("robot")
    recorder.finish(success=False)
    assert store.open(recorder.id).n_steps == 5


def test_shared_clock_lines_up_streams_recorded_at_different_rates(store, database):
    """Hand keypoints at 72 Hz and cameras at 24 and 60 Hz, control at 30 Hz, each sample stamped with the clock
    time it was taken at: every step's held value is the latest sample at or before the step, and the values it
    carries line up with the step's own time within one control step."""
    clock = simdata.FakeClock(0.0)
    from vrdagger.data.recorder import EpisodeRecorder

    meta = simdata.sim_meta("demo", cameras=False)
    meta.cameras = {"wrist": (8, 8), "external": (8, 8)}
    recorder = EpisodeRecorder(store, database, meta, clock=clock, chunk_steps=8)
    rates = {"keypoints": 72.0, "camera/wrist": 60.0, "camera/external": 24.0}
    rng = np.random.default_rng(0)
    events = []
    for stream, hz in rates.items():
        jitter = rng.uniform(-0.002, 0.002, size=400)
        events += [(k / hz + jitter[k] + 0.001, stream) for k in range(int(3 * hz))]
    control_dt = 1 / 30.0
    events += [(k * control_dt, "control") for k in range(90)]
    events.sort()
    for when, stream in events:
        clock.now = when
        if stream == "keypoints":
            keypoints = np.full((25, 7), when, np.float32)
            recorder.observe(stream, keypoints)
        elif stream.startswith("camera/"):
            frame = np.full((8, 8, 3), int(when * 50) % 256, np.uint8)
            recorder.observe(stream, frame)
        else:
            recorder.append(
                simdata.StepRecord(
                    sim_time=when,
                    proprio=np.zeros(4),
                    joint_targets=np.zeros(2),
                    ee_delta=np.zeros(9),
                    sim_state=np.zeros(3),
                    mode="human",
                )
            )
    recorder.finish()
    reader = store.open(recorder.id)
    t = reader.read("t")
    np.testing.assert_allclose(t, np.arange(90) * control_dt, atol=1e-12)
    np.testing.assert_allclose(reader.read("sim_time"), t)  # sim time and the shared clock advance together
    np.testing.assert_allclose(reader.read("wall_time") - reader.read("wall_time")[0], t, atol=1e-6)
    for stream in rates:
        sampled = reader.read(f"stream_time/{stream.replace('/', '.')}")
        have = ~np.isnan(sampled)
        assert have[5:].all()  # every stream has produced something after the first few steps
        lag = t[have] - sampled[have]
        assert (lag >= 0).all(), stream  # never a sample from the future
        assert lag.max() <= 1.5 * max(control_dt, 1 / rates[stream]), stream
        if rates[stream] >= 30.0:
            assert lag.max() <= control_dt, stream  # streams at least as fast as control: within one step
    values = reader.read("keypoints")[:, 0, 0]
    have = reader.read("keypoints_valid")
    np.testing.assert_allclose(values[have], reader.read("stream_time/keypoints")[have], atol=1e-6)
    assert np.abs(values[have] - t[have]).max() <= control_dt


def test_discard_a_bad_correction_and_undo(store, database):
    from vrdagger.data import episodes as service

    recorder, _ = simdata.record(store, database, 30, human_from=10, cameras=False)
    with database.session() as db:
        service.discard_segment(db, recorder.id, 1, reason="operator slipped")
    with database.session() as db:
        row = db.get(Episode, recorder.id)
        assert row.segments[1].discarded and row.segments[1].discard_reason == "operator slipped"
        mask = service.training_mask(row, store.open(recorder.id))
    assert mask.sum() == 10 and mask[:10].all()
    assert store.open(recorder.id).n_steps == 30  # kept on disk
    with database.session() as db:
        service.restore_segment(db, recorder.id, 1)
    with database.session() as db:
        row = db.get(Episode, recorder.id)
        assert not row.segments[1].discarded
        assert service.training_mask(row, store.open(recorder.id)).all()
        service.label_episode(db, recorder.id, success=False, notes="missed the handle")
    with database.session() as db:
        row = db.get(Episode, recorder.id)
        assert row.success is False and row.notes == "missed the handle"
        assert db.query(Segment).count() == 2


def test_the_chunk_writer_process_refuses_a_recording_that_recovery_holds(store, database):
    """A chunk writer may finish its write after the recording process died; once recovery holds the episode
    (its lock, exclusively) the writer must not touch it."""
    import fcntl

    from vrdagger.data import chunk_process
    from vrdagger.data.store_errors import StoreError

    recorder, _ = simdata.record(store, database, 20, chunk_steps=16, finish=False, chunk_process=True)
    writer = recorder.writer
    writer.flush(wait=True)
    committed = writer.n_committed
    buffers = {name: np.zeros_like(buffer) for name, buffer in writer.buffers.items()}
    writer.abandon()  # the recording process lets go of its lock, as a dead one does
    with store.abandoned(recorder.id) as abandoned:
        assert abandoned
        with pytest.raises(StoreError, match="recovery holds the recording"):
            chunk_process.shared().write(
                writer.directory, buffers, committed, committed + 16, {"committed_steps": committed + 16}, False
            )
    progress = json.loads((writer.directory / "progress.json").read_text())
    assert progress["committed_steps"] == committed
    with open(writer.directory / "lock", "a+") as lock:  # and it let go of the lock again
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
