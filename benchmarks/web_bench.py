"""Web client: the JavaScript each view loads (gzipped), navigation -> scene visible on the operator page, and
navigation -> dashboard ready, on localhost.

    python benchmarks/web_bench.py [--runs 5] [--query task=valve]   -> docs/benchmarks/web.json

Sizes are of the built page's files (frontend/dist), gzipped at level 9 like a server would; which files a view
loads is what headless Chromium fetched for it. `entry` is what index.html loads before any dynamic import;
`operator_page` everything the operator page fetched up to its scene being drawn (entry + the operator chunk and
what it imports), the figure held to 500 KB; `dashboard_chunk` the scripts the dashboard fetches beyond the home
view's (its chunk, with uPlot), held to 250 KB; its own chunk and uPlot's code are checked absent from the
operator page (a helper module both import is split out and listed as shared). The timings start
`vrdagger up --no-worker` on a free port with a temporary data directory, the suites' tiny Valve policy and one
open round on it (so the dashboard has a round, its stream and a loss chart to draw), and open each view N times
in a fresh, signed-in browser context (software WebGL): the operator page records performance.now() when the
scene GLB is first drawn, the dashboard is ready when its event stream is live and its loss chart drawn.
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import platform
import re
import secrets
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DIST = ROOT / "frontend" / "dist"
OUT = ROOT / "docs" / "benchmarks" / "web.json"
OPERATOR_BUDGET_KB = 500
DASHBOARD_BUDGET_KB = 250
ADMIN = "bench-admin"


def gz_kb(path: Path) -> float:
    return len(gzip.compress(path.read_bytes(), 9)) / 1024


def sizes(paths: list[str] | set[str]) -> dict[str, float]:
    """{dist-relative file: gzipped KB} of the page's script paths (/assets/x.js)."""
    return {p.lstrip("/"): round(gz_kb(DIST / p.lstrip("/")), 1) for p in sorted(set(paths))}


def entry_files() -> list[str]:
    html = (DIST / "index.html").read_text()
    return re.findall(r'<script[^>]+src="([^"]+\.js)"', html) + re.findall(
        r'<link rel="modulepreload"[^>]+href="([^"]+)"', html
    )


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _json(url: str, body: dict | None = None, token: str | None = None) -> dict:
    headers = {"content-type": "application/json"} | ({"authorization": f"Bearer {token}"} if token else {})
    data = json.dumps(body).encode() if body is not None else None
    with urllib.request.urlopen(urllib.request.Request(url, data=data, headers=headers), timeout=30) as answer:
        return json.loads(answer.read())


def open_round(base: str, data_dir: Path, password: str) -> str:
    """One open Valve round on the tiny policy (not started: its rollouts are not what is measured)."""
    tool = ROOT / "e2e" / "tools" / "tiny_checkpoint.py"
    checkpoint = subprocess.run(
        [sys.executable, str(tool), str(data_dir)], capture_output=True, text=True, check=True
    ).stdout.strip()
    token = _json(f"{base}/api/auth/tokens", {"name": ADMIN, "password": password})["token"]
    budgets = {"corrections_per_round": 4, "reviews_per_batch": 4, "retrain_after_samples": 4}
    return _json(f"{base}/api/rounds", {"task": "valve", "checkpoint": checkpoint, "budgets": budgets}, token)["id"]


def browse(runs: int, query: str) -> dict:
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    password = secrets.token_urlsafe(18)
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "DATA_DIR": f"{tmp}/data", "DATABASE_URL": f"sqlite:///{tmp}/web.db"}
        env |= {"ADMIN_NAME": ADMIN, "ADMIN_PASSWORD": password}
        env.pop("REDIS_URL", None)
        server = subprocess.Popen(
            [str(ROOT / ".venv" / "bin" / "vrdagger"), "up", "--no-worker", "--port", str(port)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            deadline = time.monotonic() + 60
            while True:
                try:
                    urllib.request.urlopen(f"{base}/api/health", timeout=2).close()
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        raise RuntimeError("the server did not start") from None
                    time.sleep(0.3)
            round_id = open_round(base, Path(tmp) / "data", password)
            out = subprocess.run(
                ["node", str(ROOT / "e2e" / "tools" / "web_timings.mjs"), base, str(runs), f"/?{query}",
                 f"/dashboard?round={round_id}"],
                cwd=ROOT / "e2e",
                env=env,
                capture_output=True,
                text=True,
                timeout=900,
                check=False,  # its stderr goes into the error below
            )  # fmt: skip
            if out.returncode != 0:
                raise RuntimeError(f"web_timings.mjs failed: {out.stderr.strip()[-2000:]}")
            return json.loads(out.stdout.strip().splitlines()[-1])
        finally:
            server.terminate()
            server.wait(timeout=20)


def timing(ms: list[float], page: str) -> dict:
    a = np.array(ms)
    return {
        "page": page,
        "runs": len(ms),
        "p50": round(float(np.percentile(a, 50)), 1),
        "p90": round(float(np.percentile(a, 90)), 1),
        "max": round(float(a.max()), 1),
        "all": [round(t, 1) for t in ms],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--query", default="task=valve", help="the operator page's query (default: a Valve session)")
    args = parser.parse_args()
    if not (DIST / "index.html").is_file():
        print("error: frontend/dist is not built (cd frontend && npm run build)", file=sys.stderr)
        return 1
    seen = browse(args.runs, args.query)
    operator = set().union(*(set(v["scripts"]) for v in seen["operator"]))
    dashboard = set().union(*(set(v["scripts"]) for v in seen["dashboard"]))
    dashboard_only = dashboard - set(seen["home"]["scripts"])
    entry, operator_files, dashboard_files = sizes(entry_files()), sizes(operator), sizes(dashboard_only)
    operator_kb, dashboard_kb = sum(operator_files.values()), sum(dashboard_files.values())
    shared = sorted(dashboard_only & operator)  # modules both import (a backoff helper), split out by the bundler
    # the dashboard's own: its route chunk and the charting library (uPlot's legend class names mark its code)
    own_on_operator_page = sorted(
        p for p in operator if "DashboardView" in p or b"u-legend" in (DIST / p.lstrip("/")).read_bytes()
    )
    all_js = {p.relative_to(DIST).as_posix() for p in (DIST / "assets").glob("*.js")}
    load = os.getloadavg()
    previous = json.loads(OUT.read_text()) if OUT.is_file() else None
    result = {
        "entry": {"gzip_kb": round(sum(entry.values()), 1), "files": entry},
        "operator_page": {"gzip_kb": round(operator_kb, 1), "budget_kb": OPERATOR_BUDGET_KB, "files": operator_files},
        "dashboard_chunk": {
            "gzip_kb": round(dashboard_kb, 1),
            "budget_kb": DASHBOARD_BUDGET_KB,
            "files": dashboard_files,
            "shared_with_operator_page": shared,
            "own_files_loaded_on_operator_page": own_on_operator_page,
        },
        "other_lazy_files": sizes({f"/{f}" for f in all_js} - operator - dashboard),
        "scene_visible_ms": timing([v["ms"] for v in seen["operator"]], f"/?{args.query}"),
        "dashboard_ready_ms": timing([v["ms"] for v in seen["dashboard"]], "/dashboard?round=<an open round>"),
        "acceptance": {
            "operator page JS <= 500 KB gzipped": operator_kb <= OPERATOR_BUDGET_KB,
            "dashboard chunk (charts included) <= 250 KB gzipped": dashboard_kb <= DASHBOARD_BUDGET_KB,
            "dashboard chunk and charts not loaded on the operator page": not own_on_operator_page,
        },
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "browser": "Debian chromium, headless, SwiftShader WebGL",
            "load_average_1_5_15": [round(x, 1) for x in load],  # other work on the machine slows the timings
        },
        "previous": {k: previous[k] for k in ("entry", "operator_page", "scene_visible_ms", "machine") if k in previous}
        if previous
        else None,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    keys = ("acceptance", "scene_visible_ms", "dashboard_ready_ms")
    print(
        json.dumps({k: result[k] for k in keys} | {"operator_kb": operator_kb, "dashboard_kb": dashboard_kb}, indent=2)
    )
    return 0 if all(result["acceptance"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
