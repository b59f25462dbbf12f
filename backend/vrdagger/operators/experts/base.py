"""Scripted experts: closed-loop task-space controllers that output the environment's action.

Every expert reads only the observation (proprioception and the task's privileged object state), decides its
phase from that state each step (so it can take over from any reachable mid-episode state, as a correction
does), and servoes the wrist towards a task-space target pose:

    v* = (p* - p_ee) / |p* - p_ee| min(v_max, sqrt(2 a_max |p* - p_ee|), |p* - p_ee| / dt)
    v  <- v + clip(v* - v, a_max dt)                   (acceleration-limited wrist velocity, world frame)
    dp = R_ee^T v dt
    dR = R_ee^T R*,  angle(dR) <= w dt  (axis kept)

which is the "pose in the current end-effector frame" action of `vrdagger.sim.action` (delta mode). Human-like
variation comes from `ExpertStyle`: speed, a slowly varying (Ornstein-Uhlenbeck) offset on the target, and
per-episode variation of the grasp and approach parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vrdagger.geometry.rotations import mat_to_rotvec, r6_to_mat, rotvec_to_mat
from vrdagger.operators.experts.postures import posture
from vrdagger.sim.action import ActionLayout
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT
from vrdagger.sim.tasks.base import Task


@dataclass(frozen=True)
class ExpertStyle:
    """How a synthetic operator moves. `sample` draws a person; `steady` is noise-free."""

    speed: float = 0.45  # wrist speed limit, m/s
    rot_speed: float = 2.5  # wrist angular speed limit, rad/s
    noise_pos: float = 0.003  # std of the OU target offset, m
    noise_rot: float = 0.02  # std of the OU rotation offset, rad
    noise_tau: float = 0.5  # OU time constant, s
    grasp_variation: float = 1.0  # scales the per-episode jitter of grasp/approach parameters
    finger_speed: float = 6.0  # finger joint speed limit, rad/s
    accel: float = 2.5  # wrist acceleration limit, m/s^2 (smooth, human-like starts and stops)

    @classmethod
    def sample(cls, rng: np.random.Generator) -> ExpertStyle:
        return cls(
            speed=float(rng.uniform(0.32, 0.55)),
            rot_speed=float(rng.uniform(1.8, 3.0)),
            noise_pos=float(rng.uniform(0.001, 0.004)),
            noise_rot=float(rng.uniform(0.005, 0.03)),
            noise_tau=float(rng.uniform(0.3, 0.8)),
            grasp_variation=float(rng.uniform(0.5, 1.0)),
            finger_speed=float(rng.uniform(4.0, 8.0)),
            accel=float(rng.uniform(2.0, 3.5)),
        )

    @classmethod
    def steady(cls) -> ExpertStyle:
        return cls(noise_pos=0.0, noise_rot=0.0, grasp_variation=0.0)


def frame_from_axes(distal: np.ndarray, dorsal: np.ndarray) -> np.ndarray:
    """Rotation whose columns are the hand axes x = distal, y = z x x, z = dorsal (orthonormalised).

    Gram-Schmidt of (distal, dorsal) gives the columns (x, z, x cross z = -y), reordered here."""
    gs = r6_to_mat(np.concatenate([distal, dorsal]))
    return np.stack([gs[:, 0], -gs[:, 2], gs[:, 1]], axis=-1)


class Expert:
    """Base class: wrist servo, finger rate limit, OU noise. Subclasses implement `plan`."""

    task_name: str = ""

    def __init__(
        self,
        task: Task,
        layout: ActionLayout,
        control_dt: float = 0.05,
        style: ExpertStyle | None = None,
        seed: int = 0,
        embodiment: str = DEFAULT_EMBODIMENT,
        taking_over: bool = False,
    ):
        self.task = task
        self.layout = layout
        self.dt = control_dt
        self.embodiment = embodiment
        # a correction: the first step starts in the phase the restored state is in (`takeover_phase`), as a
        # person taking over carries on; otherwise with the approach, as every demo does
        self.taking_over = taking_over
        self.base_style = style
        self.reset(seed)

    # ---- episode -------------------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Forget the phase (replan from the next observation); with a seed, redraw style and jitter."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self.style = self.base_style or ExpertStyle.sample(self.rng)
            self.jitter = self.rng.uniform(-1, 1, 8) * self.style.grasp_variation
        self.phase = "start"
        self.started_in: str | None = None  # the first step's phase: approach, or where a correction carried on
        self.phase_steps = 0
        self.ou_pos = np.zeros(3)
        self.ou_rot = np.zeros(3)
        self.noise_scale = 1.0
        self.speed_scale = 1.0
        self.v_cmd = np.zeros(3)
        self.hand_cmd: np.ndarray | None = None
        self.wrist_target: tuple[np.ndarray, np.ndarray] | None = None
        self.wrist_command: tuple[np.ndarray, np.ndarray] | None = None

    def set_phase(self, phase: str) -> None:
        if phase != self.phase:
            self.phase = phase
            self.phase_steps = 0

    def holds(self, hand_q: np.ndarray, name: str) -> bool:
        """Whether the fingers are in posture `name` (each joint within 0.35 rad of it): hooked, wrapped."""
        return bool(np.max(np.abs(hand_q - posture(self.embodiment, name))) < 0.35)

    # ---- control -------------------------------------------------------------------------------------------
    def takeover_phase(self, obs: dict[str, np.ndarray], ee_pos: np.ndarray, ee_rot: np.ndarray) -> str:
        """The phase a correction starts in from this (restored) state: the one whose target the hand can go
        straight to, as a person taking over carries on. "approach" unless a task's expert says more."""
        return "approach"

    def plan(
        self, obs: dict[str, np.ndarray], ee_pos: np.ndarray, ee_rot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (target wrist position, target wrist rotation, hand joint targets)."""
        raise NotImplementedError

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """One delta-mode action for this observation."""
        ee_pos = obs["ee_pose"][:3]
        ee_rot = r6_to_mat(obs["ee_pose"][3:9])
        if self.phase == "start":  # the first step: a demonstration approaches, a correction carries on
            self.set_phase(self.takeover_phase(obs, ee_pos, ee_rot) if self.taking_over else "approach")
            self.started_in = self.phase
        p_t, r_t, q_t = self.plan(obs, ee_pos, ee_rot)
        self.phase_steps += 1
        # slowly varying human-like offsets (smaller in precise phases: `noise_scale` set by plan)
        a = self.dt / max(self.style.noise_tau, 1e-3)
        k = np.sqrt(2 * a)
        self.ou_pos += -a * self.ou_pos + k * self.style.noise_pos * self.rng.normal(size=3)
        self.ou_rot += -a * self.ou_rot + k * self.style.noise_rot * self.rng.normal(size=3)
        p_t = p_t + self.noise_scale * self.ou_pos
        r_t = rotvec_to_mat(self.noise_scale * self.ou_rot) @ r_t
        self.noise_scale = 1.0
        self.wrist_target = (p_t, r_t)
        err = p_t - ee_pos
        dist = float(np.linalg.norm(err))
        amax = self.style.accel
        vmag = min(self.style.speed * self.speed_scale, np.sqrt(2 * amax * dist), dist / self.dt)
        v_des = err / max(dist, 1e-9) * vmag
        dv = v_des - self.v_cmd
        ndv = float(np.linalg.norm(dv))
        if ndv > amax * self.dt:
            dv *= amax * self.dt / ndv
        self.v_cmd = self.v_cmd + dv
        self.speed_scale = 1.0
        dp = ee_rot.T @ (self.v_cmd * self.dt)
        rv = mat_to_rotvec(ee_rot.T @ r_t)
        ang = np.linalg.norm(rv)
        wmax = self.style.rot_speed * self.dt
        if ang > wmax:
            rv *= wmax / ang
        d_rot = rotvec_to_mat(rv)
        # the absolute wrist pose this command asks for (what a person's wrist would be at)
        self.wrist_command = (ee_pos + ee_rot @ dp, ee_rot @ d_rot)
        q_prev = obs["hand_qpos"] if self.hand_cmd is None else self.hand_cmd
        step = self.style.finger_speed * self.dt
        self.hand_cmd = q_prev + np.clip(q_t - q_prev, -step, step)
        return self.layout.pack(self.hand_cmd, dp, d_rot)

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.act(obs)


def pose_error(ee_pos: np.ndarray, ee_rot: np.ndarray, p_t: np.ndarray, r_t: np.ndarray) -> tuple[float, float]:
    """(position error m, rotation error rad)."""
    return float(np.linalg.norm(p_t - ee_pos)), float(np.linalg.norm(mat_to_rotvec(ee_rot.T @ r_t)))


def wrap(angle: np.ndarray | float) -> np.ndarray | float:
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def expert_keypoints(expert: Expert, model=None) -> np.ndarray:
    """(25, 7) WebXR joint poses of a human hand making the expert's last command (call after `act`): the
    commanded joint targets at the commanded absolute wrist pose (the delta action composed with the measured
    end-effector pose), so keypoints -> retargeter -> absolute-mode action reproduces the expert's action."""
    from vrdagger.operators.human_hand import keypoints_for_command

    if expert.hand_cmd is None or expert.wrist_command is None:
        raise RuntimeError("expert_keypoints needs a command: call act(obs) first")
    pos, rot = expert.wrist_command
    return keypoints_for_command(expert.embodiment, expert.hand_cmd, pos, rot, model)
