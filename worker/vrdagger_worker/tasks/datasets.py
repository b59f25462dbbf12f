"""Dataset tasks: retarget a stored dataset's human keypoints to another embodiment (a derived dataset)."""

from __future__ import annotations

from celery import shared_task

from vrdagger.data.database import Database
from vrdagger.data.episodes import ExportFilter
from vrdagger.data.retarget_job import derived_episodes, resolve_retargeter, retarget_dataset
from vrdagger.data.store import EpisodeStore
from vrdagger.settings import get_settings

# the live retargeter, run offline over each episode (`vrdagger.retarget.offline`)
DEFAULT_RETARGETER = "vrdagger.retarget.offline:retargeter_for"


@shared_task(name="vrdagger.datasets.retarget", bind=True)
def retarget(
    self,
    source_filter: dict,
    embodiment_id: str,
    name: str,
    retargeter: str = DEFAULT_RETARGETER,
    database_url: str | None = None,
    data_dir: str | None = None,
) -> dict:
    """Write a derived dataset for `embodiment_id` from the episodes `source_filter` selects."""
    settings = get_settings()
    database = Database(database_url or settings.resolved_database_url)
    store = EpisodeStore(data_dir or settings.data_dir)
    try:
        spec = ExportFilter(**source_filter)
        function = resolve_retargeter(retargeter, embodiment_id)

        def progress(done: int, total: int) -> None:
            if self.request.id:
                self.update_state(state="PROGRESS", meta={"done": done, "total": total})

        dataset_id = retarget_dataset(
            store, database, source=spec, embodiment_id=embodiment_id, retarget=function, name=name, progress=progress
        )
        return {"dataset_id": dataset_id, "episodes": derived_episodes(database, dataset_id)}
    finally:
        database.dispose()
