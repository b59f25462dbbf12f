"""Teleop benchmark: a real backend (uvicorn on loopback), real live sessions, the Python synthetic client.

Measures, per path (embedded in-process actor | Redis bus with the actor on a Celery worker thread):
server processing per control step (decode is in `on_message`; tick = retarget -> env.step -> encode),
PING round trip from the client at 90 Hz hand-frame input, and sim time / wall time with 1 and 4 concurrent
sessions. Writes docs/benchmarks/teleop.json.

    .venv/bin/python benchmarks/teleop_bench.py [--seconds 8] [--skip-redis]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "teleop.json"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(settings, hub_kwargs=None):
    import uvicorn
    from vrdagger.api.app import create_app

    app = create_app(settings)
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", ws="websockets"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.05)
    return app, server, thread, port


def create_session(port: int, task: str = "valve") -> str:
    import urllib.request

    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/sessions", method="POST",
                                 data=json.dumps({"task": task}).encode(), headers={"content-type": "application/json"})
    with urllib.request.urlopen(req) as response:
        return json.loads(response.read())["id"]


async def run_clients(port: int, ids: list[str], seconds: float) -> list[dict]:
    from vrdagger.teleop.client import stream

    return await asyncio.gather(*[stream(f"ws://127.0.0.1:{port}/ws/sessions/{i}", "expert", seconds, 90.0)
                                  for i in ids])


def tick_stats(tick_ms: list[float]) -> dict:
    a = np.array(tick_ms)
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)), "max": float(a.max()),
            "n": len(a)}


def embedded(seconds: float) -> dict:
    from vrdagger.settings import Settings

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(data_dir=Path(tmp) / "data", frontend_dist=Path(tmp) / "none", redis_url=None)
        app, server, thread, port = serve(settings)
        try:
            for n in (1, 4):
                ids = [create_session(port) for _ in range(n)]
                clients = asyncio.run(run_clients(port, ids, seconds))
                hub = app.state.live_hub
                ticks, ratios = [], []
                for i in ids:
                    live = hub.sessions[i]
                    ticks.extend(np.array(live.actor.tick_seconds) * 1e3)
                    ratios.append(live.runner.summary()["realtime_ratio"])
                    live.runner.stop()
                out[f"sessions_{n}"] = {
                    "server_step_ms": tick_stats(ticks),
                    "rtt_ms_p50": float(np.median([c["rtt_ms_p50"] for c in clients])),
                    "rtt_ms_p99": float(np.max([c["rtt_ms_p99"] for c in clients])),
                    "input_rate_hz": float(np.mean([c["rate_hz"] for c in clients])),
                    "sim_over_wall_min": float(min(ratios)), "aligned_fraction": float(
                        np.mean([c["aligned"] / max(1, c["states"]) for c in clients])),
                    "recording_fraction": float(np.mean([c["recording"] / max(1, c["states"]) for c in clients])),
                    "server_latency_ms_p50": float(np.median([c["server_latency_ms_p50"] for c in clients])),
                    "errors": int(sum(c["errors"] for c in clients)),
                }
                print(n, json.dumps(out[f"sessions_{n}"]), file=sys.stderr)
        finally:
            server.should_exit = True
            thread.join(5)
    return out


def redis_path(seconds: float) -> dict:
    """Backend with REDIS_URL; actors on a real Celery worker (thread pool) consuming the `live` queue."""
    from vrdagger.testing.services import redis_server

    out = {}
    with redis_server() as url, tempfile.TemporaryDirectory() as tmp:
        os.environ["REDIS_URL"] = url
        os.environ["DATA_DIR"] = str(Path(tmp) / "data")
        from celery.contrib.testing.worker import start_worker
        from vrdagger.settings import Settings, get_settings

        get_settings.cache_clear() if hasattr(get_settings, "cache_clear") else None
        from vrdagger_worker.app import make_celery

        celery_app = make_celery()
        settings = Settings(data_dir=Path(tmp) / "data", frontend_dist=Path(tmp) / "none", redis_url=url)
        with start_worker(celery_app, pool="threads", concurrency=5, perform_ping_check=False, queues=["live"],
                          shutdown_timeout=30):
            app, server, thread, port = serve(settings)
            app.state.live_hub.celery_app = celery_app
            try:
                for n in (1, 4):
                    ids = [create_session(port) for _ in range(n)]
                    clients = asyncio.run(run_clients(port, ids, seconds))
                    out[f"sessions_{n}"] = {
                        "rtt_ms_p50": float(np.median([c["rtt_ms_p50"] for c in clients])),
                        "rtt_ms_p99": float(np.max([c["rtt_ms_p99"] for c in clients])),
                        "input_rate_hz": float(np.mean([c["rate_hz"] for c in clients])),
                        "server_latency_ms_p50": float(np.median([c["server_latency_ms_p50"] for c in clients])),
                        "poses_per_s": float(np.mean([c["poses"] / c["wall_s"] for c in clients])),
                        "aligned_fraction": float(np.mean([c["aligned"] / max(1, c["states"]) for c in clients])),
                        "errors": int(sum(c["errors"] for c in clients)),
                    }
                    print("redis", n, json.dumps(out[f"sessions_{n}"]), file=sys.stderr)
                    asyncio.run(app.state.live_hub.close())
            finally:
                server.should_exit = True
                thread.join(5)
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--skip-redis", action="store_true")
    args = parser.parse_args()
    result = {"benchmark": "teleop", "machine": {"cpus": os.cpu_count(), "loadavg_at_start": os.getloadavg()},
              "control_hz": 50.0, "input_hz": 90.0, "seconds": args.seconds, "embedded": embedded(args.seconds)}
    if not args.skip_redis:
        result["redis"] = redis_path(args.seconds)
    result["machine"]["loadavg_at_end"] = os.getloadavg()
    targets = {"server_step_p99_ms<=5": result["embedded"]["sessions_1"]["server_step_ms"]["p99"] <= 5.0,
               "rtt_p50_ms<=5": result["embedded"]["sessions_1"]["rtt_ms_p50"] <= 5.0,
               "4_sessions_sim_over_wall>=0.98": result["embedded"]["sessions_4"]["sim_over_wall_min"] >= 0.98}
    result["targets_met"] = targets
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
