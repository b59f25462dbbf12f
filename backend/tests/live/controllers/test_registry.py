"""Every mode a session can be configured with has its controller."""

from __future__ import annotations

from vrdagger.data.models import EPISODE_KINDS
from vrdagger.live.config import MODES
from vrdagger.live.controllers import CONTROLLERS
from vrdagger.live.controllers.base import ModeController


def test_each_mode_has_a_controller_recording_a_known_episode_kind():
    assert set(CONTROLLERS) == set(MODES)
    for controller in CONTROLLERS.values():
        assert issubclass(controller, ModeController) and controller.episode_kind in EPISODE_KINDS
