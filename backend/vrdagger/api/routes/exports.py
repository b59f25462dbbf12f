"""Exports: the selected episodes in a training format, streamed back as a tar archive."""

from __future__ import annotations

import shutil
import uuid

from fastapi import APIRouter, Depends, HTTPException, Request
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field
from starlette.background import BackgroundTask

from vrdagger.api.deps import get_store
from vrdagger.data.episodes import ExportFilter
from vrdagger.data.exports import FORMATS, EmptySelection, ExportError, Format, export
from vrdagger.data.exports.archive import iter_tar
from vrdagger.data.paths import EXPORT_NAME
from vrdagger.data.store import EpisodeStore

router = APIRouter(tags=["exports"])


class ExportRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    format: Format
    filter: ExportFilter = Field(default_factory=ExportFilter)
    name: str = Field(default="dataset", pattern=EXPORT_NAME.pattern,
                      description="archive and top-level directory name (letters, digits, '_', '-')")


@router.get("/api/exports/formats")
def export_formats() -> dict[str, str]:
    return FORMATS


@router.post("/api/exports", response_class=StreamingResponse,
             responses={200: {"content": {"application/x-tar": {}}},
                        404: {"description": "the selection matches no episodes"},
                        422: {"description": "bad filter, format or name"}})
def create_export(body: ExportRequest, request: Request, store: EpisodeStore = Depends(get_store)):
    work = store.data_dir / "exports" / f".tmp-{uuid.uuid4().hex}"
    try:
        target = export(store, request.app.state.database, body.format, body.filter, work, name=body.name)
    except EmptySelection as error:
        shutil.rmtree(work, ignore_errors=True)
        raise HTTPException(status_code=404, detail=str(error)) from None
    except ExportError as error:
        shutil.rmtree(work, ignore_errors=True)
        raise HTTPException(status_code=409, detail=str(error)) from None
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    filename = f"{body.name}-{body.format}.tar"
    return StreamingResponse(iter_tar(target, target.name), media_type="application/x-tar",
                             headers={"Content-Disposition": f'attachment; filename="{filename}"'},
                             background=BackgroundTask(shutil.rmtree, work, ignore_errors=True))
