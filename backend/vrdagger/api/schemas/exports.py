"""POST /api/exports's body."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from vrdagger.data.episodes import ExportFilter
from vrdagger.data.exports import Format
from vrdagger.data.paths import EXPORT_NAME


class ExportRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    format: Format
    filter: ExportFilter = Field(default_factory=ExportFilter)
    name: str = Field(
        default="dataset",
        pattern=EXPORT_NAME.pattern,
        description="archive and top-level directory name (letters, digits, '_', '-')",
    )
