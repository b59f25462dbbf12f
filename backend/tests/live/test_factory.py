"""A session gets the stream its configuration asks for: a task's actor, or a plain scene."""

from __future__ import annotations

import pytest

from vrdagger.live.actor import LiveSessionActor
from vrdagger.live.config import LiveConfig
from vrdagger.live.factory import open_stream
from vrdagger.live.scene_stream import SceneStream


def test_a_task_gets_an_actor_and_a_plain_scene_a_scene_stream():
    actor = open_stream("a", LiveConfig(task="valve"))
    scene = open_stream("b", LiveConfig(task=None, scene_id="tabletop"))
    try:
        assert isinstance(actor, LiveSessionActor) and isinstance(scene, SceneStream)
    finally:
        actor.close()
        scene.close()


def test_the_actor_refuses_a_plain_scene():
    with pytest.raises(ValueError, match="needs a task"):
        LiveSessionActor("a", LiveConfig(task=None, scene_id="tabletop"))
