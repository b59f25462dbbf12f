"""intervention: a policy drives; the operator takes over and hands back.

TAKE_OVER (CONTROL, button bit 3, or a left-hand pinch held `pinch_hold_s`) gives the operator control, and the
same again hands it back. Segments are labelled by who acts: "policy", then "human" / "intervention" (with the
step the operator took over at), then "policy" again. Without a trained policy the robot holds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from vrdagger.live.controllers.base import HUMAN, POLICY, ModeController
from vrdagger.live.policy import HoldingPolicy, Policy
from vrdagger.protocol.frames import Command, HandFrame, Phase
from vrdagger.retarget.hand_input import HandInput, pinch_distance
from vrdagger.retarget.retargeter import RetargetResult

if TYPE_CHECKING:
    from vrdagger.live.episode_recording import EpisodeRecording

PINCH_M = 0.02  # thumb tip to index tip: closer than this is a pinch


class InterventionController(ModeController):
    episode_kind = "intervention"

    def __init__(self, config, env, retargeter, policy: Policy | None = None):
        super().__init__(config, env, retargeter)
        self.policy: Policy = policy if policy is not None else HoldingPolicy(env)
        self._pinch_since: float | None = None

    def start_episode(self) -> Phase:
        self.policy.reset()  # a chunking policy forgets its history and queued actions
        self.operator_in_control = False
        return Phase.ACTIVE

    def pressed(self, command: Command) -> Command:
        if command == Command.TAKE_OVER and self.operator_in_control:
            return Command.HAND_BACK  # the same button hands back
        return command

    def watch(self, hand: HandFrame | None, now: float) -> Command | None:
        """A left-hand pinch held `pinch_hold_s` toggles who is in control (once per pinch)."""
        if hand is None or not hand.left_tracked:
            self._pinch_since = None
            return None
        left = HandInput.from_frame(hand, "left")
        if not (left.tracked and pinch_distance(left.positions) < PINCH_M):
            self._pinch_since = None
        elif self._pinch_since is None:
            self._pinch_since = now
        elif now - self._pinch_since >= self.config.pinch_hold_s:
            self._pinch_since = float("inf")  # release before the next toggle
            return Command.HAND_BACK if self.operator_in_control else Command.TAKE_OVER
        return None

    def on_command(self, command: Command, recording: EpisodeRecording) -> None:
        if command == Command.TAKE_OVER and not self.operator_in_control:
            self.operator_in_control = True
            recording.add_segment(HUMAN, "intervention", takeover_step=recording.recorded_steps)
        elif command == Command.HAND_BACK and self.operator_in_control:
            self.operator_in_control = False
            recording.add_segment(POLICY, POLICY)

    def act(self, phase: Phase, done: bool, result: RetargetResult, obs: dict | None) -> tuple[str | None, np.ndarray]:
        if self.operator_drives(phase, done):
            return self.operator_step(result)
        if phase == Phase.ACTIVE and not done:  # the policy also drives while a new operator's hand is not yet seen
            action = self.policy(obs if obs is not None else self.env.observe())
            self.env.step(action, wrist_mode="delta")
            return POLICY, action
        return self.hold(phase, done)
