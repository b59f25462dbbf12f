"""Teleop A/B: the server time per hand frame of two git revisions, measured on this machine in one run.

A p50 compared against a run from another day is only as good as the two machines were alike (these are shared
2-core machines of varying CPU models). So this benchmark checks out both revisions into temporary worktrees and
runs each one's own `benchmarks/teleop_bench.py` (embedded path, 1 session by default) alternately, `--rounds`
times, with the same interpreter: slow drifts of the machine (other load, CPU frequency) fall on both alike.

Writes docs/benchmarks/teleop_ab.json: per revision the p50 of each round and their median, and the ratio
head / base of the medians (a regression is a ratio over 1.10). Without `--base`, the base is the head of the
previous A/B run (so each run compares against the last one measured).

    .venv/bin/python benchmarks/teleop_ab.py [--base REV] [--head HEAD] [--rounds 5] [--seconds 12]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import cpu_model

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "teleop_ab.json"


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True, text=True).stdout.strip()


def measure(tree: Path, path: str, sessions: int, seconds: float) -> dict:
    """One run of the revision's own teleop benchmark; its JSON is written inside the worktree."""
    cmd = [sys.executable, "benchmarks/teleop_bench.py", "--path", path, "--sessions", str(sessions)]
    env = {**os.environ, "PYTHONPATH": str(tree / "backend")}  # that revision's package, not the installed one
    done = subprocess.run(
        [*cmd, "--seconds", str(seconds)], cwd=tree, env=env, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise SystemExit(f"teleop_bench failed in {tree}: {done.stderr.strip().splitlines()[-1:]}")
    entry = json.loads((tree / "docs/benchmarks/teleop.json").read_text())[path][f"sessions_{sessions}"]
    return {
        "server_frame_ms_p50": entry["server_frame_ms"]["p50"],
        "server_frame_cpu_ms_p50": entry["server_frame_cpu_ms"]["p50"],
        "server_tick_ms_p50": entry["server_tick_ms"]["p50"],
        "loadavg_1min": os.getloadavg()[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--base", help="the revision to compare against (default: the previous run's head)")
    parser.add_argument("--head", default="HEAD")
    parser.add_argument("--path", choices=("embedded", "redis"), default="embedded")
    parser.add_argument("--sessions", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=12.0)
    args = parser.parse_args()
    if args.base is None:
        if not OUT.exists():
            raise SystemExit(f"teleop_ab: no --base given and no previous run in {OUT.relative_to(ROOT)}")
        args.base = json.loads(OUT.read_text())["revisions"]["head"]
    revisions = {"base": git("rev-parse", args.base), "head": git("rev-parse", args.head)}
    runs: dict[str, list[dict]] = {"base": [], "head": []}
    with tempfile.TemporaryDirectory(prefix="teleop-ab-") as tmp:
        trees = {side: Path(tmp) / side for side in revisions}
        for side, rev in revisions.items():
            git("worktree", "add", "--detach", str(trees[side]), rev)
        try:
            for round_index in range(args.rounds):
                for side in ("base", "head"):
                    runs[side].append(measure(trees[side], args.path, args.sessions, args.seconds))
                    print(f"round {round_index + 1}/{args.rounds} {side}: {runs[side][-1]}", file=sys.stderr)
        finally:
            for tree in trees.values():
                git("worktree", "remove", "--force", str(tree))
    medians = {
        side: {key: statistics.median(run[key] for run in rows) for key in rows[0] if key != "loadavg_1min"}
        for side, rows in runs.items()
    }
    ratio = medians["head"]["server_frame_ms_p50"] / medians["base"]["server_frame_ms_p50"]
    result = {
        "benchmark": "teleop_ab",
        "machine": {"cpus": os.cpu_count(), "cpu_model": cpu_model()},
        "measured_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "case": {"path": args.path, "sessions": args.sessions, "seconds": args.seconds, "rounds": args.rounds},
        "revisions": revisions,
        "runs": runs,
        "medians": medians,
        "server_frame_ms_p50_head_over_base": ratio,
        "within_10_percent": ratio <= 1.10,
    }
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in ("medians", "server_frame_ms_p50_head_over_base")}, indent=1))


if __name__ == "__main__":
    main()
