"""GET /api/health's body."""

from __future__ import annotations

from pydantic import BaseModel


class Health(BaseModel):
    status: str
    versions: dict[str, str]
    database: str
    broker: str
