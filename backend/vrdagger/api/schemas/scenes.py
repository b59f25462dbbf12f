"""The scene list's items."""

from __future__ import annotations

from pydantic import BaseModel


class SceneInfo(BaseModel):
    id: str
    name: str
