"""Web client: initial JavaScript (gzipped) of the built page, and navigation -> scene visible on localhost.

    python benchmarks/web_bench.py [--runs 5] [--scene valve]   -> docs/benchmarks/web.json

Initial JavaScript is what index.html loads before any dynamic import (its module script and modulepreloads),
gzipped at level 9 like a server would; the lazy chunks (XR) are listed apart. The load time starts `vrdagger up
--no-worker` on a free port with a temporary data directory and opens the page in headless Chromium (software
WebGL) N times, each in a fresh browser context: the page records performance.now() when the scene GLB is first
drawn (performance.now() counts from the navigation start).
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import platform
import re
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
BUDGET_KB = 500


def bundle_sizes() -> dict:
    html = (DIST / "index.html").read_text()
    initial = re.findall(r'<script[^>]+src="([^"]+\.js)"', html) + re.findall(
        r'<link rel="modulepreload"[^>]+href="([^"]+)"', html
    )
    files = {p.relative_to(DIST).as_posix(): p for p in (DIST / "assets").glob("*.js")}

    def gz(path: Path) -> float:
        return len(gzip.compress(path.read_bytes(), 9)) / 1024

    initial_files = [f.lstrip("/") for f in initial]
    lazy = sorted(set(files) - set(initial_files))
    initial_kb = sum(gz(DIST / f) for f in initial_files)
    return {
        "initial_js_gzip_kb": round(initial_kb, 1),
        "budget_kb": BUDGET_KB,
        "within_budget": initial_kb <= BUDGET_KB,
        "initial_files": {f: round(gz(DIST / f), 1) for f in initial_files},
        "lazy_files": {f: round(gz(files[f]), 1) for f in lazy},
    }


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def load_times(runs: int, scene_query: str) -> list[float]:
    port = free_port()
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "DATA_DIR": f"{tmp}/data", "DATABASE_URL": f"sqlite:///{tmp}/web.db"}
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
                    urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=2).close()
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        raise RuntimeError("the server did not start") from None
                    time.sleep(0.3)
            out = subprocess.run(
                [
                    "node",
                    str(ROOT / "e2e" / "tools" / "scene_visible.mjs"),
                    f"http://127.0.0.1:{port}/?{scene_query}",
                    str(runs),
                ],
                cwd=ROOT / "e2e",
                capture_output=True,
                text=True,
                timeout=600,
                check=True,
            )
            return json.loads(out.stdout.strip().splitlines()[-1])
        finally:
            server.terminate()
            server.wait(timeout=20)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--query", default="task=valve", help="page query (default: a Valve teleop session)")
    args = parser.parse_args()
    if not (DIST / "index.html").is_file():
        print("error: frontend/dist is not built (cd frontend && npm run build)", file=sys.stderr)
        return 1
    sizes = bundle_sizes()
    times = load_times(args.runs, args.query)
    ms = np.array(times)
    result = {
        **sizes,
        "scene_visible_ms": {
            "page": f"/?{args.query}",
            "runs": len(times),
            "p50": round(float(np.percentile(ms, 50)), 1),
            "p90": round(float(np.percentile(ms, 90)), 1),
            "max": round(float(ms.max()), 1),
            "all": [round(t, 1) for t in times],
        },
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "browser": "Debian chromium, headless, SwiftShader WebGL",
        },
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: result[k] for k in ("initial_js_gzip_kb", "within_budget", "scene_visible_ms")}, indent=2))
    return 0 if sizes["within_budget"] else 1


if __name__ == "__main__":
    sys.exit(main())
