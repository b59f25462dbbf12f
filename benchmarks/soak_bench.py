"""Soak benchmark: one live session (a synthetic operator at 90 Hz, recording on) for 30 minutes against
`vrdagger up` (embedded), through `vrdagger.testing.load`. Targets: the hand-frame age at state send (the
server's `latency_ms`) p99 stable, the last 5 minutes within 20 % of the first 5; memory flat (growth <= 10 %
between the run's first and last tenth, after the warm-up). Writes the "soak" entry of docs/benchmarks/soak.json.

    .venv/bin/python benchmarks/soak_bench.py [--minutes 30]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import cpu_model
from vrdagger.testing.load import LoadPlan, run_load

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "soak.json"
WINDOW_S = 60.0
EDGE_S = 300.0  # the first and the last 5 minutes
TARGETS = {"p99_last_over_first_max": 1.2, "memory_growth_max": 0.10}


def edge_p99(windows: list[dict], first: bool, total_s: float) -> float | None:
    """The mean of the windows' p99 over the first (or last) EDGE_S of the run."""
    chosen = [
        w["latency_ms_p99"]
        for w in windows
        if w["latency_ms_p99"] is not None and ((w["t_s"] < EDGE_S) if first else (w["t_s"] >= total_s - EDGE_S))
    ]
    return float(np.mean(chosen)) if chosen else None


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--minutes", type=float, default=30.0)
    args = parser.parse_args()
    seconds = args.minutes * 60
    plan = LoadPlan(operators=1, dashboards=1, seconds=seconds, deployment="embedded", window_s=WINDOW_S)
    loadavg = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="vrdagger-soak-") as workdir:
        result = run_load(plan, Path(workdir))
    (session,) = result.sessions
    windows = session.get("windows", [])
    first, last = edge_p99(windows, True, seconds), edge_p99(windows, False, seconds)
    ratio = last / first if first and last else None
    lost = sum(e.get("lost_steps", 0) for e in result.episodes)
    out = {
        "benchmark": "soak",
        "machine": {"cpus": os.cpu_count(), "cpu": cpu_model(), "loadavg": {"start": loadavg, "end": os.getloadavg()}},
        "minutes": args.minutes,
        "targets": TARGETS,
        "errors": result.errors,
        "latency_ms": {"whole_run": result.latency_ms, "first_5_min_p99": first, "last_5_min_p99": last},
        "p99_last_over_first": ratio,
        "sim_over_wall": result.sim_over_wall["min"],
        "memory_growth": result.memory_growth,
        "memory_mb": [
            (round(t, 1), round(rss / 2**20, 1)) for t, rss in result.memory[:: max(1, len(result.memory) // 200)]
        ],
        "windows": windows,
        "recordings": {"episodes": len(result.episodes), "lost_steps": lost},
        "measured_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    out["targets_met"] = {
        "p99_stable": ratio is not None and ratio <= TARGETS["p99_last_over_first_max"],
        "memory_flat": result.memory_growth is not None and result.memory_growth <= TARGETS["memory_growth_max"],
        "no_errors": result.errors == 0 and lost == 0,
    }
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out["targets_met"], indent=1))


if __name__ == "__main__":
    main()
