"""EpisodeReader: read access to one finalised or interrupted episode of the store."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import zarr

from vrdagger.data.durable_files import read_json
from vrdagger.data.paths import check_name
from vrdagger.data.step_record import MODES
from vrdagger.data.zarr_arrays import member_array


class EpisodeReader:
    """Read access to one finalised or interrupted episode."""

    def __init__(self, directory: Path):
        self.directory = directory
        self.meta = read_json(directory / "meta.json")
        self.n_steps = int(self.meta.get("n_steps", 0))
        self.schema: dict[str, dict] = self.meta.get("schema", {})
        self._group = zarr.open_group(directory, mode="r") if self.schema else None

    @property
    def id(self) -> str:
        return self.meta["id"]

    @property
    def status(self) -> str:
        return self.meta["status"]

    @property
    def fields(self) -> list[str]:
        return list(self.schema)

    @property
    def cameras(self) -> list[str]:
        return [name.removeprefix("camera/") for name in self.schema if name.startswith("camera/")]

    def has(self, name: str) -> bool:
        return name in self.schema

    def read(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        if self._group is None or name not in self.schema:  # no group: the episode has no steps, so no fields
            raise KeyError(f"episode {self.id} has no field {name!r} (has {sorted(self.schema)})")
        stop = self.n_steps if stop is None else min(stop, self.n_steps)
        return np.asarray(member_array(self._group, name)[start:stop])

    def camera(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        check_name(name, "camera name")
        return self.read(f"camera/{name}", start, stop)

    def modes(self) -> list[str]:
        codes = self.read("mode")
        names = self.meta.get("modes", list(MODES))
        return [names[code] for code in codes]

    def size_bytes(self) -> int:
        return sum(p.stat().st_size for p in self.directory.rglob("*") if p.is_file())
