import numpy as np
import pytest

from vrdagger.geometry.rotations import axis_angle_to_mat, r6_to_mat
from vrdagger.sim.action import ActionError
from vrdagger.sim.env import VRDaggerEnv
from vrdagger.sim.state import SimState, StateError

TASKS = ("valve", "drawer", "pan")


@pytest.fixture(scope="module")
def envs():
    return {t: VRDaggerEnv(t) for t in TASKS}


def _random_actions(env, n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = rng.uniform(env.embodiment.lower, env.embodiment.upper)
        dp = rng.normal(scale=0.01, size=3)
        rot = axis_angle_to_mat(rng.normal(size=3), rng.uniform(0, 0.1))
        out.append(env.layout.pack(q, dp, rot))
    return out


@pytest.mark.parametrize("task", TASKS)
def test_observation_layout(envs, task):
    env = envs[task]
    obs, info = env.reset(seed=3, difficulty="hard")
    assert obs["hand_qpos"].shape == (12,) and obs["ee_pose"].shape == (9,)
    assert obs["privileged"].shape == (env.task.privileged_dim,)
    assert obs["fingertip_force"].shape == (5,) and obs["time"][0] == 0.0
    assert set(env.task.unpack(obs["privileged"])) == set(env.task.privileged_layout)
    assert info["difficulty"] == "hard" and info["seed"] == 3 and not info["success"]
    assert env.action_dim == 21


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_actions_same_states(envs, task):
    env = envs[task]
    actions = _random_actions(env, 30)
    traj = []
    for _ in range(2):
        env.reset(seed=11)
        states = []
        for a in actions:
            env.step(a)
            states.append(env.get_state())
        traj.append(states)
    assert all(a == b for a, b in zip(*traj, strict=True))
    env.reset(seed=12)
    assert env.get_state() != traj[0][0]


@pytest.mark.parametrize("task", TASKS)
def test_restore_and_replay_is_identical(envs, task):
    env = envs[task]
    actions = _random_actions(env, 40, seed=5)
    env.reset(seed=2)
    recorded = []
    for a in actions:
        recorded.append(env.get_state())
        env.step(a)
    final = env.get_state()
    env.reset(seed=99)  # scramble, then restore step 15 and replay the recorded actions
    env.step(actions[0])
    env.set_state(SimState.from_dict(recorded[15].to_dict()))
    for k, a in enumerate(actions[15:], start=15):
        assert env.get_state() == recorded[k]
        env.step(a)
    assert env.get_state() == final


def test_bad_actions_raise_and_leave_the_env_usable(envs):
    env = envs["valve"]
    env.reset(seed=0)
    before = env.get_state()
    good = env.hold_action()
    for bad, msg in [
        (np.full(21, np.nan), "NaN"),
        (np.r_[good[:-1], np.inf], "NaN or inf"),
        (np.zeros(20), "shape"),
        (np.zeros((2, 21)), "shape"),
        ("abc", "not numeric"),
        (np.r_[good[:12], 0, 0, 0, 1, 0, 0, 2, 0, 0], "degenerate"),
    ]:
        with pytest.raises(ActionError, match=msg):
            env.step(bad)
        assert env.get_state() == before
    env.step(good)
    assert env.step_count == 1
    with pytest.raises(ValueError, match="wrist_mode"):
        env.step(good, wrist_mode="sideways")
    with pytest.raises(ValueError, match="difficulty"):
        env.reset(seed=0, difficulty="extreme")


def test_state_from_another_task_is_refused(envs):
    with pytest.raises(StateError, match="cannot restore"):
        envs["valve"].set_state(envs["drawer"].get_state())


def test_delta_and_absolute_wrist_modes(envs):
    env = envs["valve"]
    obs, _ = env.reset(seed=0)
    p0 = obs["ee_pose"][:3].copy()
    r0 = r6_to_mat(obs["ee_pose"][3:])
    q = env.embodiment.default_pose
    for _ in range(6):  # 2 cm along the hand's own x axis per step
        obs, *_ = env.step(env.layout.pack(q, np.array([0.02, 0, 0]), np.eye(3)))
    moved = obs["ee_pose"][:3] - p0
    assert np.dot(moved, r0[:, 0]) > 0.09
    target = np.array([0.2, 0.1, 1.05])
    for _ in range(10):
        obs, *_ = env.step(env.layout.pack(q, target, np.eye(3)), wrist_mode="absolute")
    assert np.linalg.norm(obs["ee_pose"][:3] - target) < 0.005
    assert np.allclose(r6_to_mat(obs["ee_pose"][3:]), np.eye(3), atol=0.02)


def test_time_limit_truncates(envs):
    env = envs["drawer"]
    env.reset(seed=0)
    info = {}
    for k in range(env.max_steps):
        _, _, terminated, truncated, info = env.step(env.hold_action())
        assert not terminated
        assert truncated == (k == env.max_steps - 1)
    assert env.max_steps == 160 and abs(info["time"] - 8.0) < 1e-6


def test_cameras_render_rgb():
    env = VRDaggerEnv("valve", cameras=("wrist", "external"), image_size=(96, 96))
    obs, _ = env.reset(seed=0)
    for key in ("rgb_wrist", "rgb_external"):
        assert obs[key].shape == (96, 96, 3) and obs[key].dtype == np.uint8 and obs[key].std() > 1
    env.close()
