"""GET /api/health: liveness, versions, and which database and broker this process uses."""

from __future__ import annotations

from importlib import metadata

from fastapi import APIRouter, Depends
from pydantic import BaseModel
from sqlalchemy import text
from sqlalchemy.orm import Session

import vrdagger
from vrdagger.api.deps import get_db, get_settings_dep
from vrdagger.settings import Settings

router = APIRouter(tags=["health"])


class Health(BaseModel):
    status: str
    versions: dict[str, str]
    database: str
    broker: str


def _version(package: str) -> str:
    try:  # metadata, not import: importing torch costs seconds and the health check must be cheap
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


@router.get("/api/health", response_model=Health)
def health(settings: Settings = Depends(get_settings_dep), db: Session = Depends(get_db, scope="function")) -> Health:
    db.execute(text("SELECT 1"))
    return Health(
        status="ok",
        versions={"vrdagger": vrdagger.__version__, "mujoco": _version("mujoco"), "torch": _version("torch")},
        database=settings.database_kind,
        broker=settings.broker_kind,
    )
