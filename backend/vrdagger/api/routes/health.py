"""GET /api/health: liveness, versions, and which database and broker this process uses."""

from __future__ import annotations

from importlib import metadata

from fastapi import APIRouter
from sqlalchemy import text

import vrdagger
from vrdagger.api.deps import AppSettings, DbSession
from vrdagger.api.schemas.health import Health

router = APIRouter(tags=["health"])


def _version(package: str) -> str:
    try:  # metadata, not import: importing torch costs seconds and the health check must be cheap
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


@router.get("/api/health", response_model=Health)
def health(settings: AppSettings, db: DbSession) -> Health:
    db.execute(text("SELECT 1"))
    return Health(
        status="ok",
        versions={"vrdagger": vrdagger.__version__, "mujoco": _version("mujoco"), "torch": _version("torch")},
        database=settings.database_kind,
        broker=settings.broker_kind,
    )
