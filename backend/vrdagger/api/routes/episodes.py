"""Episodes: list and filter, one with its segments and media, labels, discard and undo, statistics."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Path, Query
from fastapi.responses import FileResponse
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import select
from sqlalchemy.orm import Session

from vrdagger.api.deps import get_db, get_store
from vrdagger.data import episodes as service
from vrdagger.data.media import episode_media
from vrdagger.data.models import CollectionTime, Episode, Snippet
from vrdagger.data.paths import EPISODE_ID, NAME
from vrdagger.data.store import EpisodeNotFound, EpisodeStore

router = APIRouter(tags=["episodes"])

EpisodeId = Annotated[str, Path(pattern=EPISODE_ID.pattern, description="32 lowercase hex digits")]
CameraName = Annotated[str, Path(pattern=NAME.pattern)]
# committed when the route returns, before the response is sent (see deps.get_db)
DbSession = Annotated[Session, Depends(get_db, scope="function")]


class EpisodeQuery(service.EpisodeFilter):
    limit: int = Field(default=100, ge=1, le=1000)
    offset: int = Field(default=0, ge=0)
    order: Literal["newest", "oldest"] = "newest"


class StatisticsQuery(service.EpisodeFilter):
    group_by: list[service.GroupBy] = Field(default_factory=lambda: ["task", "kind"])


class SegmentOut(BaseModel):
    index: int
    actor: str
    label: str
    start_step: int
    end_step: int | None
    takeover_step: int | None
    success: bool | None
    notes: str
    discarded: bool
    discard_reason: str | None


class EpisodeSummary(BaseModel):
    id: str
    kind: str
    status: str
    task_id: str | None
    scene_id: str | None
    embodiment_id: str | None
    operator_id: str | None
    round_id: str | None
    checkpoint_id: str | None
    parent_episode_id: str | None
    takeover_step: int | None
    dataset_id: str | None
    derived_from_id: str | None
    difficulty: str
    seed: int | None
    control_hz: float
    success: bool | None
    subtask_success: dict[str, Any]
    completion_time_s: float | None
    n_steps: int
    duration_s: float
    cameras: list[str]
    notes: str
    discarded: bool
    discard_reason: str | None
    created_at: datetime
    finished_at: datetime | None


class MediaOut(BaseModel):
    camera: str
    url: str


class SnippetOut(BaseModel):
    id: str
    centre_step: int
    window_steps: int
    uncertainty_peak: float
    rank: int
    media_url: str | None


class EpisodeDetail(EpisodeSummary):
    segments: list[SegmentOut]
    media: list[MediaOut]
    snippets: list[SnippetOut]
    fields: dict[str, dict]
    collection_time: dict[str, float] | None


class EpisodeList(BaseModel):
    total: int
    items: list[EpisodeSummary]


class EpisodeLabel(BaseModel):
    model_config = ConfigDict(extra="forbid")
    success: bool | None = None
    notes: str | None = Field(default=None, max_length=10000)
    subtask_success: dict[str, bool] | None = None


class SegmentLabel(BaseModel):
    model_config = ConfigDict(extra="forbid")
    label: str | None = Field(default=None, max_length=64)
    success: bool | None = None
    notes: str | None = Field(default=None, max_length=10000)


class Discard(BaseModel):
    model_config = ConfigDict(extra="forbid")
    reason: str = Field(default="", max_length=2000)


def _summary(row: Episode) -> dict:
    return {name: getattr(row, name) for name in EpisodeSummary.model_fields}


def _segment(segment) -> SegmentOut:
    return SegmentOut(**{name: getattr(segment, name) for name in SegmentOut.model_fields})


def _not_found(error: Exception) -> HTTPException:
    return HTTPException(status_code=404, detail=str(error).strip("'\""))


@router.get("/api/episodes", response_model=EpisodeList)
def list_episodes(query: Annotated[EpisodeQuery, Query()], db: DbSession) -> EpisodeList:
    spec = service.EpisodeFilter(**query.model_dump(include=set(service.EpisodeFilter.model_fields)))
    rows = service.select_episodes(db, spec, limit=query.limit, offset=query.offset,
                                   newest_first=query.order == "newest")
    return EpisodeList(total=service.count_episodes(db, spec), items=[_summary(row) for row in rows])


@router.get("/api/episodes/statistics")
def episode_statistics(query: Annotated[StatisticsQuery, Query()], db: DbSession) -> dict:
    spec = service.EpisodeFilter(**query.model_dump(include=set(service.EpisodeFilter.model_fields)))
    group_by = list(dict.fromkeys(query.group_by))
    return {"group_by": group_by, "groups": service.statistics(db, spec, group_by)}


@router.get("/api/episodes/{episode_id}", response_model=EpisodeDetail)
def get_episode(episode_id: EpisodeId, db: DbSession,
                store: EpisodeStore = Depends(get_store)) -> EpisodeDetail:
    try:
        row = service.get_episode(db, episode_id)
    except service.NotFound as error:
        raise _not_found(error) from None
    fields: dict[str, dict] = {}
    if row.status != "recording":
        try:
            fields = store.open(episode_id).schema
        except EpisodeNotFound:
            fields = {}
    snippets = db.scalars(select(Snippet).where(Snippet.episode_id == episode_id).order_by(Snippet.rank))
    timing = db.scalar(select(CollectionTime).where(CollectionTime.episode_id == episode_id))
    return EpisodeDetail(
        **_summary(row),
        segments=[_segment(segment) for segment in row.segments],
        media=[MediaOut(camera=camera, url=f"/api/episodes/{episode_id}/media/{camera}.mp4")
               for camera in row.cameras] if fields else [],
        snippets=[SnippetOut(id=s.id, centre_step=s.centre_step, window_steps=s.window_steps,
                             uncertainty_peak=s.uncertainty_peak, rank=s.rank,
                             media_url=f"/api/snippets/{s.id}.mp4" if s.media_path else None) for s in snippets],
        fields=fields,
        collection_time=None if timing is None else {
            "review_s": timing.review_s, "alignment_s": timing.alignment_s, "correction_s": timing.correction_s,
            "wall_clock_s": timing.wall_clock_s},
    )


class PoseTrack(BaseModel):
    """Body poses of every recorded step, replayed from the recorded simulator states (desktop playback)."""

    episode_id: str
    scene_id: str
    bodies: list[str]
    control_hz: float
    n_steps: int
    stride: int
    times: list[float]
    poses: list[list[float]] = Field(description="per step: len(bodies) x 7 floats (px, py, pz, qw, qx, qy, qz)")


@router.get("/api/episodes/{episode_id}/poses", response_model=PoseTrack)
def episode_poses(episode_id: EpisodeId, db: DbSession, store: EpisodeStore = Depends(get_store),
                  stride: Annotated[int, Query(ge=1, le=100)] = 1) -> PoseTrack:
    """The episode's pose track: every `stride`-th recorded state restored into the task's model."""
    try:
        row = service.get_episode(db, episode_id)
        if row.status == "recording":
            raise HTTPException(status_code=409, detail=f"episode {episode_id} is still being recorded")
        reader = store.open(episode_id)
    except (service.NotFound, EpisodeNotFound) as error:
        raise _not_found(error) from None
    meta, extra = reader.meta, reader.meta.get("extra") or {}
    task = row.task_id or meta.get("task_id") or extra.get("task_id")
    embodiment = row.embodiment_id or meta.get("embodiment_id") or extra.get("embodiment_id") or "xhand_right"
    if not task or not reader.has("sim_state"):
        raise HTTPException(status_code=422, detail=f"episode {episode_id} has no task or no recorded states")
    from vrdagger.sim.env import VRDaggerEnv
    from vrdagger.sim.glb_export import body_names
    from vrdagger.sim.state import SimState

    env = VRDaggerEnv(task, embodiment)
    try:
        states = reader.read("sim_state")[::stride]
        times, poses = [], []
        for vector in states:
            env.set_state(SimState(vector, env.signature))
            times.append(float(vector[0]))
            poses.append(env.body_poses().reshape(-1).round(5).tolist())
        scene_id = extra.get("scene_id") or f"{task}/{embodiment}"
        return PoseTrack(episode_id=episode_id, scene_id=scene_id, bodies=body_names(env.model),
                         control_hz=row.control_hz, n_steps=row.n_steps, stride=stride, times=times, poses=poses)
    finally:
        env.close()


@router.patch("/api/episodes/{episode_id}", response_model=EpisodeSummary)
def label_episode(episode_id: EpisodeId, body: EpisodeLabel, db: DbSession) -> dict:
    changes = body.model_dump(exclude_unset=True)
    try:
        row = service.label_episode(db, episode_id, **changes)
    except service.NotFound as error:
        raise _not_found(error) from None
    db.flush()
    return _summary(row)


@router.post("/api/episodes/{episode_id}/discard", response_model=EpisodeSummary)
def discard_episode(episode_id: EpisodeId, db: DbSession, body: Discard | None = None) -> dict:
    try:
        return _summary(service.discard_episode(db, episode_id, (body or Discard()).reason))
    except service.NotFound as error:
        raise _not_found(error) from None


@router.post("/api/episodes/{episode_id}/restore", response_model=EpisodeSummary)
def restore_episode(episode_id: EpisodeId, db: DbSession) -> dict:
    try:
        return _summary(service.restore_episode(db, episode_id))
    except service.NotFound as error:
        raise _not_found(error) from None


@router.patch("/api/episodes/{episode_id}/segments/{index}", response_model=SegmentOut)
def label_segment(episode_id: EpisodeId, index: Annotated[int, Path(ge=0)], body: SegmentLabel,
                  db: DbSession) -> SegmentOut:
    try:
        return _segment(service.label_segment(db, episode_id, index, **body.model_dump(exclude_unset=True)))
    except service.NotFound as error:
        raise _not_found(error) from None


@router.post("/api/episodes/{episode_id}/segments/{index}/discard", response_model=SegmentOut)
def discard_segment(episode_id: EpisodeId, index: Annotated[int, Path(ge=0)], body: Discard | None = None, *,
                    db: DbSession) -> SegmentOut:
    try:
        return _segment(service.discard_segment(db, episode_id, index, (body or Discard()).reason))
    except service.NotFound as error:
        raise _not_found(error) from None


@router.post("/api/episodes/{episode_id}/segments/{index}/restore", response_model=SegmentOut)
def restore_segment(episode_id: EpisodeId, index: Annotated[int, Path(ge=0)],
                    db: DbSession) -> SegmentOut:
    try:
        return _segment(service.restore_segment(db, episode_id, index))
    except service.NotFound as error:
        raise _not_found(error) from None


@router.get("/api/episodes/{episode_id}/media/{camera}.mp4", response_class=FileResponse,
            responses={200: {"content": {"video/mp4": {}}}, 404: {"description": "no such episode or camera"}})
def episode_video(episode_id: EpisodeId, camera: CameraName, start: Annotated[int | None, Query(ge=0)] = None,
                  stop: Annotated[int | None, Query(ge=1)] = None, *, db: DbSession,
                  store: EpisodeStore = Depends(get_store)) -> FileResponse:
    try:
        row = service.get_episode(db, episode_id)
        if row.status == "recording":
            raise HTTPException(status_code=409, detail=f"episode {episode_id} is still being recorded")
        path = episode_media(store, episode_id, camera, start, stop)
    except (service.NotFound, EpisodeNotFound, KeyError) as error:
        raise _not_found(error) from None
    except ValueError as error:
        raise HTTPException(status_code=422, detail=str(error)) from None
    return FileResponse(path, media_type="video/mp4")


@router.get("/api/snippets/{snippet_id}.mp4", response_class=FileResponse,
            responses={200: {"content": {"video/mp4": {}}}, 404: {"description": "no such snippet or media"}})
def snippet_video(snippet_id: EpisodeId, db: DbSession,
                  store: EpisodeStore = Depends(get_store)) -> FileResponse:
    row = db.get(Snippet, snippet_id)
    if row is None or not row.media_path:
        raise HTTPException(status_code=404, detail=f"snippet {snippet_id} has no media")
    path = store.resolve(row.media_path)  # the stored path is re-checked: it must stay inside DATA_DIR
    if not path.is_file():
        raise HTTPException(status_code=404, detail=f"media of snippet {snippet_id} is missing")
    return FileResponse(path, media_type="video/mp4")
