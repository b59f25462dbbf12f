"""One controller per live-session mode (see `base.ModeController`): `CONTROLLERS` maps `LiveConfig.mode` to it."""

from __future__ import annotations

from vrdagger.live.config import LiveConfig
from vrdagger.live.controllers.base import ModeController
from vrdagger.live.controllers.hil_takeover import HILTakeoverController
from vrdagger.live.controllers.intervention import InterventionController
from vrdagger.live.controllers.takeover import TakeoverController
from vrdagger.live.controllers.teleop import TeleopController
from vrdagger.live.policy import Policy

CONTROLLERS: dict[str, type[ModeController]] = {
    "teleop": TeleopController,
    "intervention": InterventionController,
    "takeover": TakeoverController,
    "hil_takeover": HILTakeoverController,
}


def controller_for(config: LiveConfig, env, retargeter, policy: Policy | None = None) -> ModeController:
    return CONTROLLERS[config.mode](config, env, retargeter, policy)
