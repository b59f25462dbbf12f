import numpy as np
import pytest

from vrdagger.operators.experts import ExpertStyle, make_expert
from vrdagger.operators.experts.base import expert_keypoints
from vrdagger.sim.env import VRDaggerEnv


def run(env, expert, obs):
    while True:
        obs, _, terminated, truncated, info = env.step(expert.act(obs))
        if terminated or truncated:
            return info


@pytest.mark.parametrize(
    "task,difficulty,seeds",
    [
        ("valve", "default", (0, 1, 2)),
        ("valve", "hard", (3, 4)),
        ("drawer", "default", (0, 1)),
        ("drawer", "hard", (2,)),
        ("pan", "default", (0, 1)),
        ("pan", "hard", (2,)),
    ],
)
def test_expert_solves_the_task(task, difficulty, seeds):
    env = VRDaggerEnv(task)
    for seed in seeds:
        obs, _ = env.reset(seed=seed, difficulty=difficulty)
        info = run(env, make_expert(env, seed=seed), obs)
        assert info["success"] and info["subtask_success"], (task, seed)
        assert 0 < info["completion_time"] < 8.0


@pytest.mark.parametrize("task,warmup", [("valve", 25), ("drawer", 25), ("pan", 30)])
def test_expert_takes_over_mid_episode(task, warmup):
    """A correction starts from a restored mid-episode state left by some other policy."""
    env = VRDaggerEnv(task)
    obs, _ = env.reset(seed=7)
    rng = np.random.default_rng(0)
    for _ in range(warmup):  # a wandering 'policy'
        q = rng.uniform(env.embodiment.lower, env.embodiment.upper)
        obs, *_ = env.step(env.layout.pack(q, rng.normal(scale=0.015, size=3), np.eye(3)))
    snapshot = env.get_state()
    env.reset(seed=1)
    env.set_state(snapshot)
    obs = env.observe()
    info = run(env, make_expert(env, seed=3, taking_over=True), obs)
    assert info["success"], task


def test_styles_vary_demonstrations():
    env = VRDaggerEnv("drawer")
    times = set()
    for style_seed in range(3):
        obs, _ = env.reset(seed=0)
        times.add(run(env, make_expert(env, seed=style_seed), obs)["completion_time"])
    assert len(times) > 1
    s = ExpertStyle.sample(np.random.default_rng(0))
    assert 0.3 < s.speed < 0.6


def test_expert_emits_webxr_keypoints():
    env = VRDaggerEnv("valve")
    obs, _ = env.reset(seed=0)
    expert = make_expert(env, seed=0)
    expert.act(obs)
    kp = expert_keypoints(expert)
    assert kp.shape == (25, 7)
    assert np.allclose(np.linalg.norm(kp[:, 3:], axis=1), 1.0)
    assert expert.wrist_command is not None
    assert np.allclose(kp[0, :3], expert.wrist_command[0])


def _expert_episode(env, seed: int) -> tuple[list, list[str]]:
    """The states and the phase the expert was in at each step of one episode from the start."""
    obs, _ = env.reset(seed=seed)
    expert = make_expert(env, seed=seed)
    states, phases = [], []
    while True:
        states.append(env.get_state())
        action = expert.act(obs)
        phases.append(expert.phase)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return states, phases


@pytest.mark.parametrize(
    "task,resumable",
    [
        ("valve", ("insert", "push")),
        ("drawer", ("align", "descend", "close")),
        ("pan", ("descend", "lift", "carry", "lower")),
    ],
)
def test_expert_taking_over_carries_on_in_the_phase_the_hand_is_in(task, resumable):
    """A correction taken over where the task was going well goes on from there, as a person would, rather than
    backing off to the approach pose and starting again (which taught retrained policies to hesitate)."""
    env = VRDaggerEnv(task)
    states, phases = _expert_episode(env, seed=0)
    for phase in resumable:
        steps = [t for t, p in enumerate(phases) if p == phase]
        assert steps, (task, phase, sorted(set(phases)))
        step = steps[len(steps) // 2]
        env.reset(seed=0)
        env.set_state(states[step])
        taking_over = make_expert(env, seed=5, taking_over=True)
        taking_over.act(env.observe())
        assert taking_over.phase == phase, (task, step, phase, taking_over.phase)
