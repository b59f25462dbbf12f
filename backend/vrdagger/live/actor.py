"""The live session actor: one per operator session. The same class runs in-process (embedded default) and on a
Celery worker (`live` queue) behind Redis; only the transport around it differs (`vrdagger.live.bus`).

It consumes client messages as they arrive (`on_message`: PING answered at once, bad input answered with an
ERROR frame and counted, hand frames coalesced - the latest wins -, CONTROL commands and button presses queued)
and, at the control rate, `tick`s:

    latest hand frame -> calibrated keypoints -> retarget (Eq. 1) -> env.step -> alignment -> haptics
    -> record (gated) -> POSES + STATE frames

Modes (`vrdagger.protocol.frames.Mode`):

* teleop: each episode starts with the robot holding its initial pose until the operator's hand is aligned with
  it (`align_to_start`, as takeover does; the robot would otherwise jump to wherever the hand is); then the
  operator drives, and recording is armed (auto or RECORD) and gated by alignment (paused while the mean
  keypoint error is above tau; no step is recorded while red).
* intervention: a policy drives; the operator takes over with TAKE_OVER (button bit 3, or a held left-hand
  pinch) and hands back the same way. Segments are labelled "policy" / "human".
* takeover: the simulator is restored to a recorded state and holds there (the robot hand is the "ghost") until
  the operator's hand is aligned with it; then the operator drives and the correction is recorded to the end of
  the episode (success or time limit).

Lost tracking (bit clear, or joints that are not a plausible hand) holds the last pose and says so (HOLDING).
"""

from __future__ import annotations

import logging
import math
import struct
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from vrdagger.data.store import StepRecord
from vrdagger.geometry.rotations import gram_schmidt  # scalar Gram-Schmidt: `_record` runs it every recorded step
from vrdagger.live.recording import Recorder, RecorderFactory
from vrdagger.protocol import frames
from vrdagger.protocol.frames import Button, Command, Mode, Phase, StateFlag
from vrdagger.retarget.alignment import AlignmentMonitor
from vrdagger.retarget.calibration import HandCalibration, calibrate
from vrdagger.retarget.hand_input import HandInput, pinch_distance
from vrdagger.retarget.haptics import HapticsConfig, HapticsMapper
from vrdagger.retarget.retargeter import Retargeter, RetargeterConfig

log = logging.getLogger(__name__)

MODES = {"teleop": Mode.TELEOP, "intervention": Mode.INTERVENTION, "takeover": Mode.TAKEOVER}
# HAND_FRAME button bits -> the command a press (rising edge) queues
BUTTON_COMMANDS = ((Button.RECORD, Command.RECORD), (Button.PAUSE, Command.PAUSE), (Button.RESET, Command.RESET),
                   (Button.TAKEOVER, Command.TAKE_OVER))
ENVELOPE = struct.Struct("<cI")  # kind, original byte length; then the (possibly truncated) payload
KIND_BINARY, KIND_TEXT, KIND_HELLO, KIND_STOP = b"B", b"T", b"H", b"Q"
MAX_PENDING_COMMANDS = 32
FRAME_QUANTILES = (1, 5, 10, 25, 50, 75, 90, 95, 98, 99, 99.5, 99.9, 100)  # per-frame time distribution in stats()
_NO_HAND = np.zeros((len(frames.HAND_JOINTS), 3))  # what the retargeter is given while tracking is lost (unread)


def envelope(kind: bytes, payload: bytes = b"") -> bytes:
    """Wrap a client message for the bus; oversized payloads travel truncated (the length says how big)."""
    return ENVELOPE.pack(kind, len(payload)) + payload[: frames.MAX_FRAME_BYTES + 1]


@dataclass
class LiveConfig:
    """What a live session simulates and how. `task=None` streams a plain scene (`scene_id`) without teleop."""

    task: str | None = "valve"
    embodiment: str = "xhand_right"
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
    side: str = "right"
    auto_record: bool = True
    record: bool = True
    takeover_state: list[float] | None = None  # mjSTATE_INTEGRATION vector to restore (takeover mode)
    parent_episode_id: str | None = None
    takeover_step: int | None = None
    operator_id: str | None = None
    pinch_hold_s: float = 0.6  # intervention gesture: left-hand pinch held this long toggles control
    calibration_frames: int = 15
    hand_scale: float | None = None  # a known calibration scale (skips CALIBRATE)
    retargeter: dict = field(default_factory=dict)  # RetargeterConfig fields
    haptics: dict = field(default_factory=dict)  # HapticsConfig fields
    # intervention: the trained policy that drives (a checkpoint path; the API and the worker load it)
    checkpoint: str | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.task is None and self.scene_id is None:
            raise ValueError("a live session needs a task or a scene_id")
        policy_driven = self.mode == "intervention" and self.checkpoint is not None
        if self.control_hz < 30 and not policy_driven:  # a policy runs at the rate it was trained at
            raise ValueError(f"control_hz must be at least 30 for teleoperation, got {self.control_hz}")
        if self.mode == "takeover" and self.takeover_state is None:
            raise ValueError("takeover mode needs takeover_state (the recorded state to restore)")

    def to_dict(self) -> dict:
        return asdict(self)


Policy = Callable[[dict], np.ndarray]  # observation -> delta-mode action


class LiveSessionActor:
    def __init__(self, session_id: str, config: LiveConfig, recorder_factory: RecorderFactory | None = None,
                 policy: Policy | None = None, clock: Callable[[], float] = time.monotonic):
        self.session_id = session_id
        self.config = config
        self.clock = clock
        self.recorder_factory = recorder_factory
        self.policy = policy
        self.rate_hz = float(config.control_hz)
        self.errors: Counter[int] = Counter()
        self.hand_frames = 0
        self.coalesced = 0
        self.latest_hand: frames.HandFrame | None = None
        self._latest_received = 0.0
        self._applied_hand: frames.HandFrame | None = None
        self._applied_received = 0.0
        self._buttons = 0
        self._commands: deque[tuple[Command, int]] = deque(maxlen=MAX_PENDING_COMMANDS)
        self._seq: Counter[int] = Counter()
        self.mode = MODES[config.mode]
        self.ticks = 0
        self.tick_seconds: deque[float] = deque(maxlen=4096)  # one control step: retarget -> step -> encode
        # per applied hand frame: its decode + the control step that applied it (decode -> ... -> encode)
        self.frame_seconds: deque[float] = deque(maxlen=4096)
        # the same, in this thread's CPU time: what the work costs, without the time others held the cores
        self.frame_cpu_seconds: deque[float] = deque(maxlen=4096)
        self._latest_decode_s = 0.0
        self._latest_decode_cpu_s = 0.0
        self.episodes_finished = 0
        self._recorder: Recorder | None = None
        self._finished_recorders: list[Recorder] = []  # background recorders still writing (joined at close)
        self.recorded_steps = 0
        self.recorded_while_red = 0
        self.record_failures = 0
        self.operator_in_control = self.mode != Mode.INTERVENTION
        self._pinch_since: float | None = None
        self._calibrating: list[np.ndarray] | None = None
        self.env = None
        if config.task is None:
            from vrdagger.sim.scene_stepper import SceneStepper

            self.stepper = SceneStepper(config.scene_id)
            self.model = self.stepper.model
            self.scene_id = config.scene_id
        else:
            self._init_env()
        from vrdagger.sim.glb_export import body_names

        self.bodies = body_names(self.model)

    # ---- setup -----------------------------------------------------------------------------------------------
    def _init_env(self) -> None:
        from vrdagger.sim.assembly import HAND_PREFIX
        from vrdagger.sim.env import VRDaggerEnv

        c = self.config
        self.env = VRDaggerEnv(c.task, c.embodiment, control_hz=c.control_hz, physics_dt=c.physics_dt,
                               time_limit=c.time_limit, wrist_mode="absolute", terminate_on_success=False)
        self.model = self.env.model
        self.scene_id = c.scene_id or f"{c.task}/{c.embodiment}"
        self.retargeter = Retargeter(self.env.embodiment, RetargeterConfig(**c.retargeter))
        self.alignment = AlignmentMonitor(c.tau, c.hysteresis)
        self.haptics = HapticsMapper(len(self.env.embodiment.fingertips), HapticsConfig(**c.haptics))
        self.calibration = HandCalibration(scale=c.hand_scale or 1.0)
        sites = [self.env.embodiment.keypoints[k] for k in self.retargeter.keypoint_names]
        self._site_ids = np.array([self.model.site(HAND_PREFIX + s).id for s in sites])
        self.seed = c.seed
        self._start_episode()

    def _start_episode(self) -> None:
        c = self.config
        self.env.reset(seed=self.seed, difficulty=c.difficulty)
        if self.mode == Mode.TAKEOVER:
            from vrdagger.sim.state import SimState

            self.env.set_state(SimState(np.asarray(c.takeover_state, dtype=np.float64), self.env.signature))
        aligning = self.mode == Mode.TAKEOVER or (self.mode == Mode.TELEOP and c.align_to_start and c.task)
        self.phase = Phase.ALIGNING if aligning else Phase.ACTIVE
        self.armed = c.record and (c.auto_record or self.mode == Mode.TAKEOVER)
        self.done = False
        self.retargeter.reset()
        self.operator_in_control = self.mode != Mode.INTERVENTION
        self.recorded_steps = 0

    def reset_episode(self, seed: int | None = None) -> None:
        """End the current episode (interrupted if unfinished) and start a new one from `seed` (default: the
        previous seed + 1). The last hand frame is forgotten: the robot holds its initial pose until a new one."""
        self._end_episode(status="interrupted")
        self.seed = self.seed + 1 if seed is None else int(seed)
        if hasattr(self.policy, "reset"):  # a chunking policy forgets its history and queued actions
            self.policy.reset()
        self._start_episode()
        self.latest_hand = self._applied_hand = None

    # ---- messages --------------------------------------------------------------------------------------------
    def next_seq(self, kind: frames.FrameType) -> int:
        self._seq[kind] += 1
        return self._seq[kind] - 1

    @property
    def sim_time(self) -> float:
        return self.env.time if self.env is not None else self.stepper.time

    def hello(self) -> bytes:
        info = {"protocol": frames.VERSION, "session_id": self.session_id, "scene_id": self.scene_id,
                "bodies": self.bodies, "rate_hz": self.rate_hz, "mode": self.config.mode,
                "task": self.config.task, "embodiment": self.config.embodiment if self.env is not None else None,
                "tau": self.config.tau,
                "fingers": list(self.env.embodiment.finger_names) if self.env is not None else []}
        return frames.encode_hello(self.next_seq(frames.FrameType.HELLO), self.sim_time, info)

    def error(self, code: int, message: str) -> bytes:
        self.errors[int(code)] += 1
        return frames.encode_error(self.next_seq(frames.FrameType.ERROR), self.sim_time, code, message)

    def on_envelope(self, message: bytes, received_at: float | None = None) -> list[tuple[bytes, bool]]:
        """One bus message (see `envelope`) -> frames to send at once, (bytes, droppable)."""
        received_at = self.clock() if received_at is None else received_at
        kind, length = ENVELOPE.unpack_from(message)
        payload = message[ENVELOPE.size:]
        if kind == KIND_HELLO:
            return [(self.hello(), False)]
        if kind == KIND_TEXT:
            return [(self.error(frames.ErrorCode.MALFORMED, "text messages are not part of the protocol"), False)]
        if length > frames.MAX_FRAME_BYTES:
            return [(self.error(frames.ErrorCode.TOO_LARGE,
                                f"frame of {length} bytes exceeds {frames.MAX_FRAME_BYTES}"), False)]
        reply = self.on_message(payload, received_at)
        return [] if reply is None else [(reply, False)]

    def on_message(self, data: bytes | str, received_at: float | None = None) -> bytes | None:
        """Decode one client message; answer PING with PONG and bad input with an ERROR frame."""
        if isinstance(data, str):
            return self.error(frames.ErrorCode.MALFORMED, "text messages are not part of the protocol")
        decode_start, decode_cpu_start = time.perf_counter(), time.thread_time()
        try:
            header, body = frames.decode_client_frame(data)
        except frames.FrameError as exc:
            return self.error(exc.code, str(exc))
        decode_s = time.perf_counter() - decode_start
        decode_cpu_s = time.thread_time() - decode_cpu_start
        if header.type == frames.FrameType.PING:
            return frames.encode_pong(self.next_seq(frames.FrameType.PONG), self.sim_time, header.time, time.time())
        if header.type == frames.FrameType.CONTROL:
            self._commands.append((body.command, body.argument))
            return None
        hand: frames.HandFrame = body
        pressed = hand.buttons & ~self._buttons
        self._buttons = hand.buttons
        for bit, command in BUTTON_COMMANDS:
            if pressed & bit:
                if command == Command.TAKE_OVER and self.operator_in_control and self.mode == Mode.INTERVENTION:
                    command = Command.HAND_BACK
                self._commands.append((command, 0))
        if self.latest_hand is not None and self.latest_hand is not self._applied_hand:
            self.coalesced += 1  # never applied: the newer frame replaces it
        self.latest_hand = hand
        self._latest_received = self.clock() if received_at is None else received_at
        self._latest_decode_s = decode_s
        self._latest_decode_cpu_s = decode_cpu_s
        self.hand_frames += 1
        return None

    # ---- commands --------------------------------------------------------------------------------------------
    def _apply(self, command: Command, argument: int) -> None:
        if command == Command.RECORD:
            self.armed = self.config.record
        elif command == Command.PAUSE:
            self.armed = False
        elif command == Command.RESET:
            self.reset_episode(argument or None)
        elif command == Command.DISCARD:
            if self._recorder is not None:
                self._recorder.discard("discarded by the operator")
                self._finished_recorders.append(self._recorder)
                self._recorder = None
                self.recorded_steps = 0
        elif command == Command.TAKE_OVER and self.mode == Mode.INTERVENTION and not self.operator_in_control:
            self.operator_in_control = True
            if self._recorder is not None:
                self._recorder.add_segment("human", "intervention", takeover_step=self.recorded_steps)
        elif command == Command.HAND_BACK and self.mode == Mode.INTERVENTION and self.operator_in_control:
            self.operator_in_control = False
            if self._recorder is not None:
                self._recorder.add_segment("policy", "policy")
        elif command == Command.CALIBRATE:
            self._calibrating = []

    def _gesture(self, now: float) -> None:
        """Intervention: a left-hand pinch held `pinch_hold_s` toggles who is in control."""
        hand = self.latest_hand
        if self.mode != Mode.INTERVENTION or hand is None or not hand.left_tracked:
            self._pinch_since = None
            return
        left = HandInput.from_frame(hand, "left")
        if left.tracked and pinch_distance(left.positions) < 0.02:
            if self._pinch_since is None:
                self._pinch_since = now
            elif now - self._pinch_since >= self.config.pinch_hold_s:
                self._commands.append((Command.HAND_BACK if self.operator_in_control else Command.TAKE_OVER, 0))
                self._pinch_since = float("inf")  # release before the next toggle
        else:
            self._pinch_since = None

    # ---- the control step ------------------------------------------------------------------------------------
    def tick(self, now: float | None = None) -> list[tuple[bytes, bool]]:
        """One control period: step the simulation and return POSES + STATE frames (droppable)."""
        start, cpu_start = time.perf_counter(), time.thread_time()
        now = self.clock() if now is None else now
        self.ticks += 1
        if self.env is None:
            self.stepper.advance_to(self.stepper.time + 1.0 / self.rate_hz)
            out = [(frames.encode_poses(self.next_seq(frames.FrameType.POSES), self.stepper.time,
                                        self.stepper.body_poses()), True)]
            self.tick_seconds.append(time.perf_counter() - start)
            return out
        self._gesture(now)
        while self._commands:
            self._apply(*self._commands.popleft())
        hand_frame = self.latest_hand
        fresh = hand_frame is not None and hand_frame is not self._applied_hand
        self._applied_hand, self._applied_received = hand_frame, self._latest_received
        hand = HandInput.from_frame(hand_frame, self.config.side) if hand_frame is not None else None
        tracked = hand is not None and hand.tracked
        human = self.calibration.apply(hand.positions) if tracked else None
        if tracked and self._calibrating is not None:
            self._calibrating.append(hand.positions.copy())
            if len(self._calibrating) >= self.config.calibration_frames:
                self.calibration = calibrate(self._calibrating, self.retargeter)
                self._calibrating = None
                self.retargeter.reset()
        result = self.retargeter.solve(human if tracked else _NO_HAND, now, tracked)
        env = self.env
        if self.phase == Phase.ALIGNING and tracked and not self.done:  # control starts on the tick the hand matches
            if self.alignment.matches(human[self.retargeter.human_index], env.data.site_xpos[self._site_ids]):
                self.phase = Phase.ACTIVE
        state_before = env.get_state().vector if self._will_record() else None
        obs_before = env.observe() if state_before is not None else None
        operator_drives = self.operator_in_control and self.phase == Phase.ACTIVE and not self.done \
            and self.retargeter.initialised
        if operator_drives:
            action = env.layout.pack(result.q, result.trans, result.rot)
            env.step(action, wrist_mode="absolute")
            actor = "human"
        elif self.mode == Mode.INTERVENTION and self.phase == Phase.ACTIVE and not self.done:
            obs = obs_before if obs_before is not None else env.observe()
            action = self.policy(obs) if self.policy is not None else env.hold_action()
            env.step(action, wrist_mode="delta")
            actor = "policy"
        else:  # holding: aligning, episode over, or no hand seen yet
            action = env.hold_action()
            if not self.done and not (self.phase == Phase.ALIGNING and self.mode == Mode.TAKEOVER):
                env.step(action, wrist_mode="delta")  # a takeover holds the restored state itself, clock stopped
            actor = None
        robot = env.data.site_xpos[self._site_ids]
        aligned = self.alignment.update(human[self.retargeter.human_index] if tracked else None, robot)
        amplitude = self.haptics.update(env.data.sensordata[env.index.touch_adr])
        recording = False
        if actor is not None and state_before is not None:
            if aligned.ok or actor == "policy":  # the alignment gate: nothing the operator does is recorded while red
                try:
                    self._record(state_before, obs_before, action, actor, hand_frame, aligned.error, aligned.ok)
                    recording = True
                except Exception:  # noqa: BLE001 - the session goes on; the failure is counted and logged
                    self.record_failures += 1
                    log.exception("live session %s: recording failed; recording disarmed", self.session_id)
                    self.armed = False
                    self._recorder = None
        if self._recorder is not None and getattr(self._recorder, "failed", False):
            self.record_failures += 1
            log.error("live session %s: recording failed (%s); recording disarmed", self.session_id,
                      getattr(self._recorder, "error", None))
            self.armed = False
            self._recorder = None
        self._check_episode_end()
        flags = StateFlag(0)
        flags |= StateFlag.ALIGNED if aligned.ok else 0
        flags |= StateFlag.RECORDING if recording else 0
        flags |= StateFlag.TRACKING if tracked else 0
        flags |= StateFlag.HOLDING if (hand_frame is not None and not tracked) else 0
        flags |= StateFlag.OPERATOR if self.operator_in_control else 0
        flags |= StateFlag.DONE if self.done else 0
        flags |= StateFlag.SUCCESS if env.success else 0
        latency = (self.clock() - self._applied_received) * 1e3 if hand_frame is not None else float("nan")
        state = frames.StateFrame(
            ack=hand_frame.seq if hand_frame is not None else 0xFFFFFFFF, alignment_error=aligned.error,
            tau=self.config.tau, latency_ms=latency, flags=int(flags), mode=self.mode,
            phase=Phase.DONE if self.done else self.phase, errors=sum(self.errors.values()),
            recorded=self.recorded_steps, haptics=amplitude)
        t = env.time
        out = [(frames.encode_poses(self.next_seq(frames.FrameType.POSES), t, env.body_poses()), True),
               (frames.encode_state(self.next_seq(frames.FrameType.STATE), t, state), True)]
        elapsed = time.perf_counter() - start
        self.tick_seconds.append(elapsed)
        if fresh:
            self.frame_seconds.append(elapsed + self._latest_decode_s)
            self.frame_cpu_seconds.append(time.thread_time() - cpu_start + self._latest_decode_cpu_s)
        return out

    def _will_record(self) -> bool:
        return self.armed and not self.done and self.phase == Phase.ACTIVE and self.recorder_factory is not None

    def _record(self, state_vector, obs, action, actor, hand_frame, error, aligned) -> None:
        env = self.env
        if self._recorder is None:
            self._recorder = self.recorder_factory(self._episode_meta())
            label = "correction" if self.mode == Mode.TAKEOVER else ("demonstration" if actor == "human" else "policy")
            self._recorder.add_segment(actor, label, takeover_step=0 if self.mode == Mode.TAKEOVER else None)
        n = env.embodiment.n_joints
        a = np.asarray(action, dtype=np.float64)
        if actor == "human":  # absolute wrist target -> pose in the current end-effector frame (the policy's action)
            p_ee, q_ee = obs["ee_pose"][:3], obs["ee_pose"][3:]
            r_ee = gram_schmidt(q_ee)
            r_rel = r_ee.T @ gram_schmidt(a[n + 3:n + 9])
            delta = np.concatenate([r_ee.T @ (a[n:n + 3] - p_ee), r_rel[:, 0], r_rel[:, 1]])
        else:
            delta = a[n:]
        keypoints = hand_frame.right if (hand_frame is not None and self.config.side == "right") else (
            hand_frame.left if hand_frame is not None else None)
        self._recorder.append(StepRecord(
            sim_time=float(state_vector[0]), proprio=np.concatenate([obs["hand_qpos"], obs["ee_pose"]]),
            joint_targets=a[:n], ee_delta=delta, sim_state=state_vector,
            keypoints=None if actor == "policy" or keypoints is None else np.asarray(keypoints, np.float32),
            mode=actor, alignment_error=float(error) if math.isfinite(error) else float("nan"), aligned=bool(aligned),
            recording=True))
        self.recorded_steps += 1
        if actor == "human" and not aligned:
            self.recorded_while_red += 1

    def _episode_meta(self) -> dict:
        c, env = self.config, self.env
        kind = {Mode.TELEOP: "demo", Mode.INTERVENTION: "intervention", Mode.TAKEOVER: "correction"}[self.mode]
        # scene_id / embodiment_id are foreign keys of the episodes table: they go in `extra` until those rows exist
        return {"kind": kind, "task_id": c.task,
                "operator_id": c.operator_id, "session_id": self.session_id,
                "parent_episode_id": c.parent_episode_id, "takeover_step": c.takeover_step,
                "difficulty": c.difficulty, "seed": self.seed, "control_hz": c.control_hz,
                "sim_signature": env.signature, "joint_names": list(env.embodiment.joint_names),
                "extra": {"calibration": self.calibration.to_dict(), "tau": c.tau, "scene_id": self.scene_id,
                          "embodiment_id": c.embodiment}}

    def _check_episode_end(self) -> None:
        env = self.env
        if self.done:
            return
        if env.success or env.step_count >= env.max_steps:
            self.done = True
            self._end_episode(status="finalised")
            self.episodes_finished += 1

    def _end_episode(self, status: str) -> None:
        if self._recorder is None:
            return
        env = self.env
        if status == "finalised":
            info = env.info()
            self._recorder.finish(success=bool(env.success), completion_time_s=info["completion_time"])
        else:
            self._recorder.interrupt()
        self._finished_recorders = [r for r in self._finished_recorders if _writing(r)] + [self._recorder]
        self._recorder = None

    def close(self, timeout_s: float = 30.0) -> None:
        """End the session: an unfinished episode is interrupted, and background recorders are waited for."""
        if self.env is not None:
            if self._recorder is not None:
                self._recorder.interrupt()
                self._finished_recorders.append(self._recorder)
                self._recorder = None
            for recorder in self._finished_recorders:
                join = getattr(recorder, "join", None)
                if join is not None and not join(timeout_s):
                    log.error("live session %s: an episode was still being written at close", self.session_id)
            self._finished_recorders = []
            self.env.close()

    def stats(self) -> dict:
        """Counters and timing percentiles (ms): `tick_ms` per control step (retarget -> step -> encode),
        `frame_ms` per applied hand frame (its decode + the step that applied it)."""
        ticks = np.array(self.tick_seconds) * 1e3
        per_frame = np.array(self.frame_seconds) * 1e3
        per_frame_cpu = np.array(self.frame_cpu_seconds) * 1e3

        def pct(a: np.ndarray, q: float) -> float | None:
            return float(np.percentile(a, q)) if len(a) else None

        return {"ticks": self.ticks, "hand_frames": self.hand_frames, "coalesced": self.coalesced,
                "errors": {str(k): v for k, v in self.errors.items()}, "sim_time": self.sim_time,
                "tick_ms_p50": pct(ticks, 50), "tick_ms_p99": pct(ticks, 99),
                "frame_ms_p50": pct(per_frame, 50), "frame_ms_p99": pct(per_frame, 99),
                "frame_ms_max": float(per_frame.max()) if len(per_frame) else None, "frames_applied": len(per_frame),
                "frame_cpu_ms_p50": pct(per_frame_cpu, 50), "frame_cpu_ms_p99": pct(per_frame_cpu, 99),
                "frame_ms_quantiles": {str(q): pct(per_frame, q) for q in FRAME_QUANTILES},
                "recorded_steps": self.recorded_steps, "recorded_while_red": self.recorded_while_red,
                "record_failures": self.record_failures, "episodes_finished": self.episodes_finished}


def _writing(recorder) -> bool:
    """A background recorder whose thread has not finished writing yet."""
    join = getattr(recorder, "join", None)
    return join is not None and not join(0)
