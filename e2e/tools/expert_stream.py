"""Write the scripted Valve expert's human hand stream (25 WebXR joints per frame) to a JSON file for the e2e tests.

The expert is closed-loop in its own simulation of the same task, seed and difficulty the e2e session uses: each
control step it reads the observation, decides its action, and the parametric human hand
(`vrdagger.operators.human_hand`) gives the 25 joints of a hand making that command (the commanded wrist pose and
finger targets). The page's emulated headset replays one sample per XR frame; the live session retargets them.

    python e2e/tools/expert_stream.py OUT.json [--task valve] [--seed 0] [--difficulty default]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def expert_stream(task: str, seed: int, difficulty: str, control_hz: float, extra_s: float) -> dict:
    from vrdagger.geometry.rotations import r6_to_mat
    from vrdagger.operators.experts import make_expert
    from vrdagger.operators.human_hand import keypoints_for_command
    from vrdagger.sim.env import VRDaggerEnv

    env = VRDaggerEnv(task, control_hz=control_hz)
    obs, _ = env.reset(seed=seed, difficulty=difficulty)
    expert = make_expert(env, seed=seed)
    n = env.embodiment.n_joints
    frames, success, steps = [], False, 0
    hold_after = int(extra_s * control_hz)
    while True:
        ee_pos, ee_rot = obs["ee_pose"][:3], r6_to_mat(obs["ee_pose"][3:9])
        action = expert.act(obs)
        dp = action[n : n + 3]
        d_rot = r6_to_mat(action[n + 3 : n + 9])
        # the absolute wrist pose the delta action commands, and the commanded fingers
        frames.append(keypoints_for_command(env.embodiment.name, expert.hand_cmd, ee_pos + ee_rot @ dp, ee_rot @ d_rot))
        obs, _, _terminated, truncated, info = env.step(action)
        steps += 1
        if info.get("success"):
            success = True
        if (success and hold_after <= 0) or truncated:
            break
        if success:
            hold_after -= 1
    joints = np.asarray(frames, dtype=np.float32)
    return {
        "task": task,
        "seed": seed,
        "difficulty": difficulty,
        "control_hz": control_hz,
        "steps": steps,
        "expert_success": success,
        "joints": joints.round(5).tolist(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--task", default="valve")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--difficulty", default="default")
    parser.add_argument("--control-hz", type=float, default=50.0)
    parser.add_argument("--extra-s", type=float, default=0.5, help="keep streaming this long after success")
    args = parser.parse_args(argv)
    stream = expert_stream(args.task, args.seed, args.difficulty, args.control_hz, args.extra_s)
    if not stream["expert_success"]:
        print(f"error: the {args.task} expert did not succeed (seed {args.seed})", file=sys.stderr)
        return 1
    with open(args.out, "w") as f:
        json.dump(stream, f)
    print(f"{args.out}: {len(stream['joints'])} frames, expert succeeded in {stream['steps']} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
