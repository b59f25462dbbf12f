"""EpisodeRecorder: what the live session and the rollouts call to record an episode.

    recorder = EpisodeRecorder(store, database, EpisodeMeta(kind="correction", task_id="valve", ...))
    recorder.add_segment("policy", "attempt")
    recorder.observe("keypoints", hand, t)      # streams at their own rate (hand 72-90 Hz, cameras 30 Hz)
    recorder.append(StepRecord(...))            # one control step; held stream values fill what it lacks
    recorder.add_segment("human", "correction", takeover_step=k)
    recorder.finish(success=True, notes="...")

The database row is committed (status "recording") before the first step, so a crash always leaves a row and
a directory that `recover_interrupted` can pair up. All steps are on one clock: `clock()` (monotonic seconds)
minus the recording's start; wall time is the Unix time at that instant, sim time comes from the simulator.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from vrdagger.data.database import Database
from vrdagger.data.episode_meta import ROW_FIELDS, EpisodeMeta
from vrdagger.data.models import SEGMENT_ACTORS, CollectionTime, Episode, Segment, new_id, utc_now
from vrdagger.data.paths import check_name
from vrdagger.data.step_record import StepRecord, step_row
from vrdagger.data.store import EpisodeStore
from vrdagger.data.store_errors import StoreError


class EpisodeRecorder:
    def __init__(
        self,
        store: EpisodeStore,
        database: Database,
        meta: EpisodeMeta,
        *,
        episode_id: str | None = None,
        clock: Callable[[], float] = time.monotonic,
        chunk_steps: int = 32,
        fsync_chunks: bool = False,
        background_writes: bool = True,
        chunk_process: bool = False,
    ):
        meta.validate()
        self.store = store
        self.database = database
        self.meta = meta
        self.id = episode_id or new_id()
        self.clock = clock
        self._t0 = clock()
        self._wall0 = time.time()
        self._held: dict[str, tuple[Any, float]] = {}
        self._segments: list[dict] = []
        self._last_step_t = 0.0
        # the directory (with its lock) first, then the row: a directory without a row is always ours to clean
        self.writer = store.create(
            self.id,
            self._store_meta(),
            chunk_steps=chunk_steps,
            fsync_chunks=fsync_chunks,
            background=background_writes,
            chunk_process=chunk_process,
        )
        try:
            with database.session() as db:
                db.add(Episode(id=self.id, status="recording", **{k: getattr(meta, k) for k in ROW_FIELDS}))
        except BaseException:
            self.writer.abandon()
            raise
        self.finished = False

    def _store_meta(self) -> dict:
        meta = asdict(self.meta)
        meta["start_wall_time"] = self._wall0
        return meta

    # --- time ----------------------------------------------------------------------------------------------
    def now(self) -> float:
        """The shared clock: seconds since this recording started."""
        return self.clock() - self._t0

    @property
    def n_steps(self) -> int:
        return self.writer.n_steps

    # --- streams -------------------------------------------------------------------------------------------
    def observe(self, stream: str, value: Any, t: float | None = None) -> None:
        """A sample of an asynchronous stream ("keypoints" or "camera/<name>") taken at shared-clock time t.

        The next `append` uses the latest sample taken at or before its own time (sample and hold), and
        records that sample's time in stream_time/<stream>.
        """
        if stream != "keypoints":
            if not stream.startswith("camera/"):
                raise StoreError(f"unknown stream {stream!r}: 'keypoints' or 'camera/<name>'")
            check_name(stream.removeprefix("camera/"), "camera name")
        # copied: a renderer or a network buffer may reuse the array before the next step takes it
        self._held[stream] = (np.array(value, copy=True), self.now() if t is None else float(t))

    def _held_at(self, stream: str, t: float) -> tuple[Any, float] | None:
        held = self._held.get(stream)
        if held is None or held[1] > t:
            return None  # nothing yet, or a sample from after this step (it cannot have informed it)
        return held

    def _fill_streams(self, step: StepRecord, t: float) -> None:
        """Give every step (at time t) the same fields: each declared camera and the keypoints, with the time
        each value was sampled at (NaN when the stream has produced nothing yet)."""
        unknown = set(step.cameras) - set(self.meta.cameras)
        if unknown:
            raise StoreError(f"camera(s) {sorted(unknown)} not declared in EpisodeMeta.cameras")
        for name, (height, width) in self.meta.cameras.items():
            key = f"camera/{name}"
            if name in step.cameras:
                step.stream_times.setdefault(key, t)
            elif (held := self._held_at(key, t)) is not None:
                step.cameras[name], step.stream_times[key] = held
            else:
                step.cameras[name] = np.zeros((height, width, 3), np.uint8)
                step.stream_times[key] = float("nan")
        if step.keypoints is not None:
            step.stream_times.setdefault("keypoints", t)
        elif (held := self._held_at("keypoints", t)) is not None:
            step.keypoints, step.stream_times["keypoints"] = held
        else:
            step.stream_times["keypoints"] = float("nan")

    # --- steps and segments --------------------------------------------------------------------------------
    def append(self, step: StepRecord) -> int:
        if self.finished:
            raise StoreError("episode already finished")
        if step.t is None:
            step.t = self.now()
        if step.wall_time is None:
            step.wall_time = self._wall0 + step.t
        self._fill_streams(step, step.t)
        if not self._segments:
            self.add_segment("human" if step.mode == "human" else "policy")
        self._last_step_t = step.t
        return self.writer.append_row(step_row(step, len(self._segments) - 1))

    def add_segment(self, actor: str, label: str = "", *, takeover_step: int | None = None, notes: str = "") -> int:
        """Start a new labelled segment at the next step (closing the current one). Returns its index."""
        if actor not in SEGMENT_ACTORS:
            raise ValueError(f"unknown actor {actor!r} (one of {', '.join(SEGMENT_ACTORS)})")
        start = self.n_steps
        if self._segments and self._segments[-1]["start_step"] == start:
            # nothing recorded in the current segment yet: relabel it instead of leaving an empty one
            self._segments[-1].update(actor=actor, label=label, takeover_step=takeover_step, notes=notes)
            index = self._segments[-1]["index"]
            with self.database.session() as db:
                row = db.query(Segment).filter_by(episode_id=self.id, index=index).one()
                row.actor, row.label, row.takeover_step, row.notes = actor, label, takeover_step, notes
            self.writer.set_segments(self._segments)
            return index
        index = len(self._segments)
        with self.database.session() as db:
            if self._segments:
                self._segments[-1]["end_step"] = start
                db.query(Segment).filter_by(episode_id=self.id, index=index - 1).update({"end_step": start})
            db.add(
                Segment(
                    episode_id=self.id,
                    index=index,
                    actor=actor,
                    label=label,
                    start_step=start,
                    takeover_step=takeover_step,
                    notes=notes,
                )
            )
        self._segments.append(
            {
                "index": index,
                "actor": actor,
                "label": label,
                "start_step": start,
                "end_step": None,
                "takeover_step": takeover_step,
                "notes": notes,
            }
        )
        self.writer.set_segments(self._segments)
        return index

    # --- the end -------------------------------------------------------------------------------------------
    def finish(
        self,
        *,
        success: bool | None = None,
        subtask_success: dict[str, bool] | None = None,
        completion_time_s: float | None = None,
        notes: str | None = None,
        collection_time: dict[str, float] | None = None,
        status: str = "finalised",
    ) -> Episode:
        """Finalise the store (atomic), then commit the row. `status="interrupted"` ends a recording that was
        cut short on purpose (e.g. the operator's headset disconnected for good)."""
        if self.finished:
            raise StoreError("episode already finished")
        if status not in ("finalised", "interrupted"):
            raise ValueError(f"an episode ends finalised or interrupted, not {status!r}")
        n = self.n_steps
        if self._segments:
            self._segments[-1]["end_step"] = n
        try:
            final = self.writer.close(
                {
                    "status": status,
                    "success": success,
                    "subtask_success": subtask_success or {},
                    "completion_time_s": completion_time_s,
                    "notes": self.meta.notes if notes is None else notes,
                    "segments": self._segments,
                    "finished_wall_time": time.time(),
                    "duration_s": self._last_step_t,
                }
            )
        except BaseException:
            self.writer.abandon()  # left for recovery, which salvages what reached the disk
            raise
        self.finished = True
        duration = self._last_step_t
        with self.database.session() as db:
            row = self._row(db)
            row.status = status
            row.n_steps = final["n_steps"]
            row.duration_s = float(duration or 0.0)
            row.success = success
            row.subtask_success = subtask_success or {}
            row.completion_time_s = completion_time_s
            row.cameras = sorted(self.meta.cameras)
            row.store_path = self.store.relative_path(self.id)
            row.finished_at = utc_now()
            if notes is not None:
                row.notes = notes
            db.query(Segment).filter(Segment.episode_id == self.id, Segment.end_step.is_(None)).update({"end_step": n})
            if collection_time is not None:
                db.add(
                    CollectionTime(
                        episode_id=self.id,
                        operator_id=self.meta.operator_id,
                        round_id=self.meta.round_id,
                        **collection_time,
                    )
                )
        with self.database.session() as db:
            return self._row(db)

    def _row(self, db: Session) -> Episode:
        row = db.get(Episode, self.id)
        if row is None:
            raise StoreError(f"episode {self.id} has no database row (deleted while recording?)")
        return row

    def interrupt(self) -> Episode:
        return self.finish(status="interrupted")

    def __enter__(self) -> EpisodeRecorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if not self.finished:
            self.interrupt()
