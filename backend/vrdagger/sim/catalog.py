"""Keep the database's catalog (tasks, scenes, embodiments) in step with what the simulator ships.

Episodes, rounds and sessions reference these rows by id, so they must exist before anything records. Run at
every start: new entries are inserted, names and descriptions refreshed, nothing is ever deleted (old
episodes keep pointing at what they were recorded with).
"""

from __future__ import annotations

from sqlalchemy.orm import Session

from vrdagger.data.database import Database
from vrdagger.data.models import Embodiment, Scene, Task
from vrdagger.sim.embodiment import available_embodiments, load_embodiment
from vrdagger.sim.scenes import all_scenes
from vrdagger.sim.tasks import TASKS


def _upsert(db: Session, model, key: str, **fields) -> None:
    row = db.get(model, key)
    if row is None:
        db.add(model(id=key, **fields))
        return
    for name, value in fields.items():
        setattr(row, name, value)


def sync_catalog(database: Database) -> dict[str, int]:
    with database.session() as db:
        for task_id, task_class in TASKS.items():
            _upsert(
                db,
                Task,
                task_id,
                name=task_id.capitalize(),
                description=task_class.description,
                subtasks=[task_class.subtask_name],
            )
        db.flush()
        scenes, embodiments = all_scenes(), available_embodiments()
        for entry in scenes.values():
            _upsert(db, Scene, entry.id, name=entry.name, task_id=entry.task if entry.task in TASKS else None)
        for embodiment_id in embodiments:
            spec = load_embodiment(embodiment_id)
            _upsert(
                db,
                Embodiment,
                embodiment_id,
                name=spec.description or spec.name,
                n_joints=spec.n_joints,
                joint_names=list(spec.joint_names),
            )
    return {"tasks": len(TASKS), "scenes": len(scenes), "embodiments": len(embodiments)}
