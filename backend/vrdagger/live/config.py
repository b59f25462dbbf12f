"""What a live session simulates and how (`LiveConfig`), and the modes it can run in."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from vrdagger.protocol.frames import Mode
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT

# LiveConfig.mode -> the mode STATE frames carry; each has its controller (`vrdagger.live.controllers`)
# a HIL takeover behaves as a takeover on the wire; only what it records differs (a "hil_correction")
MODES = {
    "teleop": Mode.TELEOP,
    "intervention": Mode.INTERVENTION,
    "takeover": Mode.TAKEOVER,
    "hil_takeover": Mode.TAKEOVER,
}
TAKEOVER_MODES = ("takeover", "hil_takeover")
DEFAULT_COUNTDOWN_S = 3.0  # a takeover's countdown before the correction records
MAX_COUNTDOWN_S = 10.0


@dataclass
class LiveConfig:
    """What a live session simulates and how. `task=None` streams a plain scene (`scene_id`) without teleop."""

    task: str | None = "valve"
    embodiment: str = DEFAULT_EMBODIMENT
    difficulty: str = "default"
    seed: int = 0
    mode: str = "teleop"
    scene_id: str | None = None
    control_hz: float = 50.0
    physics_dt: float = 0.002
    time_limit: float = 60.0
    tau: float = 0.15
    hysteresis: float = 0.0
    align_to_start: bool = True  # teleop: hold the robot until the operator's hand matches it (no jump at start)
    # once the hand matches (the gate turns green), the robot holds, simulation frozen, this long more before
    # control and recording start (Phase.COUNTDOWN; the hand leaving alignment restarts aligning); 0: none.
    # None: the mode's default, DEFAULT_COUNTDOWN_S before a takeover's correction, none before a teleop
    # demonstration (its operator starts at will, recording armed; the same countdown runs there when asked for)
    countdown_s: float | None = None
    side: str = "right"
    auto_record: bool = True
    record: bool = True
    takeover_state: list[float] | None = None  # mjSTATE_INTEGRATION vector to restore (takeover mode)
    parent_episode_id: str | None = None
    takeover_step: int | None = None
    round_id: str | None = None  # the active-loop round a correction belongs to (a `rounds` row), or None
    review_s: float = 0.0  # the operator's review before this session (watching + deciding), for CollectionTime
    operator_id: str | None = None  # a `users` row (episodes reference it), or None
    pinch_hold_s: float = 0.6  # intervention gesture: left-hand pinch held this long toggles control
    calibration_frames: int = 15
    hand_scale: float | None = None  # a known calibration scale (skips CALIBRATE)
    retargeter: dict = field(default_factory=dict)  # RetargeterConfig fields
    haptics: dict = field(default_factory=dict)  # HapticsConfig fields
    # intervention: the trained policy that drives (a checkpoint path; the API and the worker load it)
    checkpoint: str | None = None
    # a demonstration recorded as training data at the policy's rate (as takeovers are): below 30 Hz allowed
    policy_rate: bool = False

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.task is None and self.scene_id is None:
            raise ValueError("a live session needs a task or a scene_id")
        # a policy runs at the rate it was trained at, and a correction of its rollout is recorded at that rate
        policy_rate = (self.mode == "intervention" and self.checkpoint is not None) or self.mode in TAKEOVER_MODES
        policy_rate = policy_rate or self.policy_rate
        if self.control_hz < 30 and not policy_rate:
            raise ValueError(f"control_hz must be at least 30 for teleoperation, got {self.control_hz}")
        if not self.control_hz >= 5:
            raise ValueError(f"control_hz must be at least 5, got {self.control_hz}")
        if self.countdown_s is None:
            self.countdown_s = DEFAULT_COUNTDOWN_S if self.mode in TAKEOVER_MODES else 0.0
        if not 0.0 <= self.countdown_s <= MAX_COUNTDOWN_S:
            raise ValueError(f"countdown_s must be within [0, {MAX_COUNTDOWN_S}] s, got {self.countdown_s}")
        if self.mode in TAKEOVER_MODES and self.takeover_state is None:
            raise ValueError("takeover mode needs takeover_state (the recorded state to restore)")

    def to_dict(self) -> dict:
        return asdict(self)
