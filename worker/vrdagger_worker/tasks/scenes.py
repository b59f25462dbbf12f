"""Scene tasks: compile a scene in the worker and report what it holds (the skeleton's first real task)."""

from __future__ import annotations

from celery import shared_task

from vrdagger.sim.glb_export import body_names, model_to_glb
from vrdagger.sim.scenes import compiled_model


@shared_task(name="vrdagger.scenes.summary")
def scene_summary(scene_id: str) -> dict:
    model = compiled_model(scene_id)
    return {
        "scene_id": scene_id,
        "bodies": body_names(model),
        "nq": model.nq,
        "nv": model.nv,
        "glb_bytes": len(model_to_glb(model)),
    }
