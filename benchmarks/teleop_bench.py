"""Teleop benchmark: a real backend (uvicorn on loopback), real live sessions, the Python synthetic client.

Two topologies (`--path embedded|redis|both`):

* embedded: the backend process hosts the live session actors (threads, `InProcessBus`), as `vrdagger up`;
* redis: the backend bridges each socket through Redis to an actor on a Celery worker process consuming the
  `live` queue (`celery -A vrdagger_worker.app worker -Q live`, prefork), as `docker-compose.yml` deploys it.

The clients run in a separate process (like a headset), one asyncio stream per session at 90 Hz hand-frame
input with a PING every 9 frames. Per path and number of concurrent sessions (default 1 and 4):

* server processing per applied hand frame: decode -> retarget -> env.step -> encode (the actor's own timer;
  `frame_ms`), and per control step (`tick_ms`);
* PING round trip at the client (p50 / p99);
* sim time / wall time, seen by the client (STATE sim times against arrival times, after a 1 s warm-up) and
  by the actor's runner.

Writes docs/benchmarks/teleop.json. Timings on a shared machine are only as good as its idle time: the load
average at start and end is recorded.

    .venv/bin/python benchmarks/teleop_bench.py [--path both] [--seconds 20] [--sessions 1,4]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "teleop.json"
CONTROL_HZ = 50.0
INPUT_HZ = 90.0
TARGETS = {"server_frame_ms_p99": 5.0, "rtt_ms_p50": 5.0, "sim_over_wall_min": 0.98}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def serve(settings):
    import uvicorn
    from vrdagger.api.app import create_app

    app = create_app(settings)
    port = free_port()
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", ws="websockets", ws_max_size=1 << 20)
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 60
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.05)
    from vrdagger.testing.accounts import token_for

    # the sessions and the client process sign in as `vrdagger client` does: a bearer token in VRDAGGER_TOKEN
    os.environ["VRDAGGER_TOKEN"] = token_for(app, "bench-operator", "operator")
    try:
        yield app, port
    finally:
        server.should_exit = True
        thread.join(10)


def create_session(port: int, task: str = "valve") -> str:
    body = json.dumps({"task": task, "control_hz": CONTROL_HZ, "time_limit": 600.0}).encode()
    req = urllib.request.Request(
        f"http://127.0.0.1:{port}/api/sessions",
        method="POST",
        data=body,
        headers={"content-type": "application/json", "authorization": f"Bearer {os.environ['VRDAGGER_TOKEN']}"},
    )
    with urllib.request.urlopen(req) as response:
        return json.loads(response.read())["id"]


def run_clients(port: int, ids: list[str], seconds: float) -> list[dict]:
    """The clients in their own process (a headset is not inside the server's interpreter)."""
    cmd = [sys.executable, __file__, "--client", str(port), "--seconds", str(seconds), *ids]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds * 4 + 120, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"client process failed: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout)


def client_main(port: int, ids: list[str], seconds: float) -> None:
    from vrdagger.live.client import stream

    token = os.environ["VRDAGGER_TOKEN"]  # set by serve() in the parent process

    async def all_clients():
        return await asyncio.gather(
            *[stream(f"ws://127.0.0.1:{port}/ws/sessions/{i}", "expert", seconds, INPUT_HZ, token=token) for i in ids]
        )

    print(json.dumps(asyncio.run(all_clients())))


def summarise(clients: list[dict], servers: list[dict]) -> dict:
    def values(rows, key):
        return [r[key] for r in rows if r.get(key) is not None]

    return {
        "sessions": len(clients),
        "server_frame_ms": {
            "p50": float(np.median(values(servers, "frame_ms_p50"))),
            "p99": float(max(values(servers, "frame_ms_p99"))),
            "max": float(max(values(servers, "frame_ms_max"))),
            "frames": int(sum(values(servers, "frames_applied"))),
        },
        # the actor thread's CPU time for the same work: the cost without the time others held the 2 cores
        # per quantile, the worst session's value: the curve the plot draws
        "server_frame_ms_quantiles": {
            q: float(max(s["frame_ms_quantiles"][q] for s in servers)) for q in servers[0]["frame_ms_quantiles"]
        },
        "server_frame_cpu_ms": {
            "p50": float(np.median(values(servers, "frame_cpu_ms_p50"))),
            "p99": float(max(values(servers, "frame_cpu_ms_p99"))),
        },
        "server_tick_ms": {
            "p50": float(np.median(values(servers, "tick_ms_p50"))),
            "p99": float(max(values(servers, "tick_ms_p99"))),
            "ticks": int(sum(values(servers, "ticks"))),
        },
        "rtt_ms_p50": float(np.median(values(clients, "rtt_ms_p50"))),
        "rtt_ms_p99": float(max(values(clients, "rtt_ms_p99"))),
        "input_rate_hz": float(np.mean(values(clients, "rate_hz"))),
        "sim_over_wall_min": float(min(values(clients, "sim_over_wall"))),
        "sim_over_wall_runner_min": float(min(values(servers, "realtime_ratio"))),
        "dropped_ticks": int(sum(values(servers, "dropped_ticks"))),
        "aligned_fraction": float(np.mean([c["aligned"] / max(1, c["states"]) for c in clients])),
        "recording_fraction": float(np.mean([c["recording"] / max(1, c["states"]) for c in clients])),
        "server_latency_ms_p50": float(np.median(values(clients, "server_latency_ms_p50"))),
        "errors": int(sum(c["errors"] for c in clients)),
        "note": "server_*_ms p99/max and sim_over_wall_min: worst session; p50: median over sessions",
    }


def targets(entry: dict) -> dict:
    return {
        "server_frame_ms_p99<=5": entry["server_frame_ms"]["p99"] <= TARGETS["server_frame_ms_p99"],
        "rtt_ms_p50<=5": entry["rtt_ms_p50"] <= TARGETS["rtt_ms_p50"],
        "sim_over_wall>=0.98": entry["sim_over_wall_min"] >= TARGETS["sim_over_wall_min"],
    }


def acceptance(result: dict) -> dict:
    """The issue's lines: per-frame server time p99 and client round trip p50 of a session (1 session), and
    sim time / wall time with 4 concurrent sessions on the 2 cores, on both paths. `targets_met` also applies
    every target to every case, for the record (with 4 sessions on 2 cores the frame tail is the cores' queue)."""
    out = {}
    for path in ("embedded", "redis"):
        one, four = result.get(path, {}).get("sessions_1"), result.get(path, {}).get("sessions_4")
        out[path] = {
            "1 session: server_frame_ms_p99<=5": one and one["targets_met"]["server_frame_ms_p99<=5"],
            "1 session: rtt_ms_p50<=5": one and one["targets_met"]["rtt_ms_p50<=5"],
            "4 sessions: sim_over_wall>=0.98": four and four["targets_met"]["sim_over_wall>=0.98"],
        }
    out["all_met"] = all(v is True for path in ("embedded", "redis") for v in out[path].values())
    return out


def measure(port: int, sessions: list[int], seconds: float, collect) -> dict:
    out = {}
    for n in sessions:
        ids = [create_session(port) for _ in range(n)]
        clients = run_clients(port, ids, seconds)
        entry = summarise(clients, collect(ids))
        entry["targets_met"] = targets(entry)
        out[f"sessions_{n}"] = entry
        print(f"  {n} session(s): {json.dumps(entry)}", file=sys.stderr)
    return out


def embedded(seconds: float, sessions: list[int]) -> dict:
    from vrdagger.settings import Settings

    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(data_dir=Path(tmp) / "var" / "data", frontend_dist=Path(tmp) / "none", redis_url=None)
        with serve(settings) as (app, port):
            hub = app.state.live_hub

            def collect(ids: list[str]) -> list[dict]:
                out = []
                for i in ids:
                    live = hub.sessions.pop(i)
                    out.append(live.runner.summary())
                    live.runner.stop()
                    live.thread.join(5)
                    live.actor.close()
                return out

            return measure(port, sessions, seconds, collect)


@contextlib.contextmanager
def live_worker(env: dict, concurrency: int):
    """A Celery worker process on the `live` queue (prefork, as deployed)."""
    from vrdagger.cli import worker_command

    cmd = worker_command(concurrency, "live", "prefork")  # as `vrdagger worker` runs it (log level INFO)
    with tempfile.TemporaryFile() as log:
        process = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            yield process
        finally:
            process.terminate()
            try:
                process.wait(30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(10)
            if process.returncode not in (0, -15):
                log.seek(0)
                print(log.read().decode(errors="replace")[-3000:], file=sys.stderr)


def redis_path(seconds: float, sessions: list[int]) -> dict:
    from celery import Celery
    from vrdagger.live.redis_bus import stop_remote
    from vrdagger.settings import Settings
    from vrdagger.testing.services import redis_server

    with redis_server() as url, tempfile.TemporaryDirectory() as tmp:
        data_dir = Path(tmp) / "var" / "data"
        env = {**os.environ, "REDIS_URL": url, "DATA_DIR": str(data_dir), "OMP_NUM_THREADS": "1"}
        settings = Settings(data_dir=data_dir, frontend_dist=Path(tmp) / "none", redis_url=url)
        results = Celery("vrdagger-bench", broker=url, backend=url)
        with serve(settings) as (app, port), live_worker(env, max(sessions)):
            hub = app.state.live_hub

            def collect(ids: list[str]) -> list[dict]:
                tasks = []
                for i in ids:
                    live = hub.sessions.pop(i)
                    stop_remote(url, i)
                    tasks.append(live.task_id)
                return [results.AsyncResult(t).get(timeout=60) for t in tasks]

            return measure(port, sessions, seconds, collect)


def nines(q: float) -> float:
    """A quantile (%) on an axis that spreads the tail: 90 -> 1, 99 -> 2, 99.9 -> 3 (100, the max, -> ~3.3)."""
    return -float(np.log10((100.05 - q) / 100))


def plot(result: dict) -> None:
    """docs/benchmarks/teleop_frame_time.png: server time per hand frame against its quantile, per case."""
    try:
        import matplotlib
    except ImportError:  # the bench extra (make bench) installs it
        print("matplotlib is not installed: no plot", file=sys.stderr)
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for path, style in (("embedded", "-"), ("redis", "--")):
        for case, colour in (("sessions_1", "tab:blue"), ("sessions_4", "tab:orange")):
            entry = result.get(path, {}).get(case)
            if not entry or "server_frame_ms_quantiles" not in entry:
                continue
            quantiles = entry["server_frame_ms_quantiles"]
            ax.plot(
                [nines(float(q)) for q in quantiles],
                list(quantiles.values()),
                style,
                color=colour,
                marker=".",
                label=f"{path}, {entry['sessions']} session{'s' if entry['sessions'] > 1 else ''}",
            )
    ax.axhline(TARGETS["server_frame_ms_p99"], color="grey", lw=0.8)
    ax.axvline(nines(99), color="grey", lw=0.8, ls=":")
    ticks = [10, 50, 90, 99, 99.9, 100]
    ax.set_xticks([nines(q) for q in ticks], ["10", "50", "90", "99", "99.9", "max"])
    ax.set_yscale("log")
    ax.set_xlabel("quantile of hand frames (%)")
    ax.set_ylabel("decode -> retarget -> step -> encode (ms)")
    ax.set_title(f"Server time per hand frame, {result['input_hz']:.0f} Hz input, {result['machine']['cpus']} cores")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT.with_name("teleop_frame_time.png"), dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--path", choices=("embedded", "redis", "both"), default="both")
    parser.add_argument("--seconds", type=float, default=20.0)  # ~1000 frames a session: p99 is the 10th worst
    parser.add_argument("--sessions", default="1,4", help="comma-separated numbers of concurrent sessions")
    parser.add_argument("--client", type=int, help=argparse.SUPPRESS)  # internal: the client process
    parser.add_argument("ids", nargs="*", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.client:
        client_main(args.client, args.ids, args.seconds)
        return
    sessions = [int(n) for n in args.sessions.split(",")]
    result = {
        "benchmark": "teleop",
        "machine": {"cpus": os.cpu_count(), "loadavg_at_start": os.getloadavg()},
        "control_hz": CONTROL_HZ,
        "input_hz": INPUT_HZ,
        "seconds": args.seconds,
        "task": "valve",
        "embodiment": "xhand_right",
        "targets": TARGETS,
    }
    previous = json.loads(OUT.read_text()) if OUT.exists() else {}
    # keep the other path's numbers when only one path is run, and the previous run beside this one
    result.update({k: previous[k] for k in ("embedded", "redis") if k in previous})
    if previous:
        result["previous_run"] = {k: previous.get(k) for k in ("machine", "embedded", "redis", "acceptance")}
    for path, run in (("embedded", embedded), ("redis", redis_path)):
        if args.path in (path, "both"):
            print(f"{path}:", file=sys.stderr)
            result[path] = {**run(args.seconds, sessions), "measured_at": time.strftime("%Y-%m-%dT%H:%M:%S")}
    result["machine"]["loadavg_at_end"] = os.getloadavg()
    result["targets_met"] = {
        path: {k: v["targets_met"] for k, v in result[path].items() if k.startswith("sessions_")}
        for path in ("embedded", "redis")
        if path in result
    }
    result["acceptance"] = acceptance(result)
    if previous:
        result["p50_vs_previous"] = p50_vs_previous(result, previous)
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    plot(result)
    print(json.dumps(result["acceptance"], indent=1))


def p50_vs_previous(result: dict, previous: dict) -> dict:
    """Server time per frame, p50, against the previous run per path and session count: a change is a regression
    only beyond noise (within 10 %)."""
    out = {}
    for path in ("embedded", "redis"):
        for case, now in result.get(path, {}).items():
            before = previous.get(path, {}).get(case)
            if case.startswith("sessions_") and isinstance(before, dict) and now is not before:
                ratio = now["server_frame_ms"]["p50"] / before["server_frame_ms"]["p50"]
                out[f"{path}/{case}"] = {"ratio": ratio, "within_10_percent": ratio <= 1.10}
    return out


if __name__ == "__main__":
    main()
