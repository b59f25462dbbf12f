"""Exports: the selected episodes in a training format, streamed back as a tar archive."""

from __future__ import annotations

import shutil
import uuid

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import StreamingResponse
from starlette.background import BackgroundTask

from vrdagger.api.auth_deps import require_role
from vrdagger.api.deps import Store
from vrdagger.api.schemas.exports import ExportRequest
from vrdagger.data.exports import FORMATS, EmptySelection, ExportError, export
from vrdagger.data.exports.archive import iter_tar

router = APIRouter(tags=["exports"])


@router.get("/api/exports/formats")
def export_formats() -> dict[str, str]:
    return FORMATS


@router.post(
    "/api/exports",
    response_class=StreamingResponse,
    dependencies=[require_role("manager")],
    responses={
        200: {"content": {"application/x-tar": {}}},
        404: {"description": "the selection matches no episodes"},
        422: {"description": "bad filter, format or name"},
    },
)
def create_export(body: ExportRequest, request: Request, store: Store):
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
    return StreamingResponse(
        iter_tar(target, target.name),
        media_type="application/x-tar",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
        background=BackgroundTask(shutil.rmtree, work, ignore_errors=True),
    )
