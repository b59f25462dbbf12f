"""The `tiny` preset end to end through the real command, its own real Celery worker, MuJoCo and SQLite: killed
(SIGKILL) after a few jobs and run again (its worker gone with it, nothing finished done twice), then the report's
structure, and every number in it recomputed from the run's own files (job results, the chains' databases)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import select

from vrdagger.active.rounds import CORRECTION_KINDS
from vrdagger.data.models import CollectionTime, Episode, Round
from vrdagger.experiment.plan import build_plan
from vrdagger.experiment.presets import PRESETS
from vrdagger.experiment.run_state import RunDir

pytestmark = pytest.mark.slow
TINY = PRESETS["tiny"]


def _vrdagger(*args: str, timeout: float = 1800) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("REDIS_URL", "DATABASE_URL", "DATA_DIR")}
    return subprocess.run(
        [sys.executable, "-m", "vrdagger.cli", *args], capture_output=True, text=True, timeout=timeout, env=env
    )


def _finished(run: RunDir) -> dict[str, str]:
    return {j.key: r["finished"] for j in build_plan(TINY) if (r := run.result(j.key)) is not None}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> tuple[RunDir, Path, dict[str, str]]:
    """The run killed by SIGKILL once 4 jobs are done (its worker dies with it), then run again to the end."""
    root = tmp_path_factory.mktemp("experiment")
    run_dir, out = root / "run", root / "report"
    run = RunDir(run_dir)
    env = {k: v for k, v in os.environ.items() if k not in ("REDIS_URL", "DATABASE_URL", "DATA_DIR")}
    first = subprocess.Popen(
        [sys.executable, "-m", "vrdagger.cli", "experiment", "run", "--preset", "tiny", "--run-dir", str(run_dir)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 1200
    while len(_finished(run)) < 4 and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    worker_pid = int((run.worker_dir / "worker.pid").read_text())
    first.send_signal(signal.SIGKILL)
    first.wait()
    finished_first = _finished(run)
    assert 4 <= len(finished_first) < len(build_plan(TINY)), finished_first
    deadline = time.monotonic() + 30
    while Path(f"/proc/{worker_pid}").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not Path(f"/proc/{worker_pid}").exists(), "the run's worker outlived the run"
    status = _vrdagger("experiment", "status", "--preset", "tiny", "--run-dir", str(run_dir))
    assert status.returncode == 0, status.stderr
    assert f"jobs: {len(finished_first)} of {len(build_plan(TINY))} done" in status.stdout, status.stdout
    assert "now: not running" in status.stdout, status.stdout
    second = _vrdagger("experiment", "run", "--preset", "tiny", "--run-dir", str(run_dir))
    assert second.returncode == 0, second.stderr[-3000:]
    assert f"{len(build_plan(TINY))} of {len(build_plan(TINY))} done" in second.stdout
    report = _vrdagger("experiment", "report", "--preset", "tiny", "--run-dir", str(run_dir), "--out", str(out))
    assert report.returncode == 0, report.stderr[-3000:]
    return run, out, finished_first


def test_a_continued_run_redoes_no_finished_job(tiny_run):
    run, _, finished_first = tiny_run
    for key, finished in finished_first.items():
        assert run.result(key)["finished"] == finished, key  # type: ignore[index]
    config = run.config()
    assert config["preset"]["name"] == "tiny" and config["code"]["commit"] and len(config["continued"]) == 1


def test_the_report_has_every_part(tiny_run):
    _, out, _ = tiny_run
    results = json.loads((out / "results.json").read_text())
    assert results["jobs"]["done"] == results["jobs"]["planned"] == len(build_plan(TINY))
    for task in TINY.tasks:
        for difficulty in ("default", "hard"):
            rows = results["table_one"][task][difficulty]
            assert sorted(rows) == sorted(TINY.configurations)
            for row in rows.values():
                assert row["success"]["n"] == len(TINY.seeds) and 0 <= row["success"]["mean"] <= 100
        for method in TINY.methods:
            times = results["collection_time"][task][method]
            assert set(times["parts_per_sample_s"]) == {"watching_s", "deciding_s", "aligning_s", "correcting_s"}
            parts = sum(times["parts_per_sample_s"][p]["mean"] for p in times["parts_per_sample_s"])
            assert parts == pytest.approx(times["per_sample_s"]["mean"])
        assert set(results["signal_check"][task]["hit_rates"]) == {"mc_dropout", "random", "action_change"}
        assert set(results["calibration"][task]) == {"default", "hard"}
    text = (out / "report.md").read_text()
    for heading in ("## Table I", "## Data-collection time per sample", "## The uncertainty signal", "## Calibration"):
        assert heading in text
    commands = (out / "COMMANDS.md").read_text()
    for name in ("results.json", "report.md", "success_vs_demos.png", "collection_time.png", "signal_trace.png"):
        assert f"| {name} | `vrdagger experiment report" in commands
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_table_one_comes_from_the_evaluations(tiny_run):
    run, out, _ = tiny_run
    results = json.loads((out / "results.json").read_text())
    for task in TINY.tasks:
        for model in TINY.configurations:
            for difficulty in ("default", "hard"):
                rates = [
                    100 * run.result(f"evaluate/{task}/{model}/s{seed}")["difficulties"][difficulty]["success_rate"]  # type: ignore[index]
                    for seed in TINY.seeds
                ]
                success = results["table_one"][task][difficulty][model]["success"]
                assert success["values"] == pytest.approx(rates)
                assert success["mean"] == pytest.approx(np.mean(rates))
                assert success["std"] == pytest.approx(np.std(rates, ddof=1))


def test_collection_time_comes_from_the_chains_databases(tiny_run):
    run, out, _ = tiny_run
    results = json.loads((out / "results.json").read_text())
    for task in TINY.tasks:
        for method in TINY.methods:
            per_sample = []
            for seed in TINY.seeds:
                chain = run.result(f"rounds/{task}/{method}/s{seed}")
                assert chain is not None and [r["index"] for r in chain["rounds"]] == [1, 2]
                place = run.place(chain["place"])
                with place.open_database() as database, database.session() as db:
                    rounds = [r.id for r in db.scalars(select(Round).where(Round.index <= 2))]
                    rows = db.scalars(select(CollectionTime).where(CollectionTime.round_id.in_(rounds))).all()
                    samples = db.scalars(
                        select(Episode).where(
                            Episode.round_id.in_(rounds),
                            Episode.kind.in_(CORRECTION_KINDS),
                            Episode.status == "finalised",
                            Episode.discarded.is_(False),
                        )
                    ).all()
                assert len(samples) == 2 * TINY.corrections_per_round
                per_sample.append(sum(r.review_s + r.alignment_s + r.correction_s for r in rows) / len(samples))
            assert results["collection_time"][task][method]["per_sample_s"]["values"] == pytest.approx(per_sample)


def test_signal_check_rates_come_from_its_episodes(tiny_run):
    run, out, _ = tiny_run
    results = json.loads((out / "results.json").read_text())
    for task in TINY.tasks:
        for name in ("mc_dropout", "random", "action_change"):
            any_of_3 = []
            for seed in TINY.seeds:
                check = run.result(f"signal/{task}/s{seed}")
                assert check is not None and check["episodes"]
                judged = [e for e in check["episodes"] if e["boundary"] is not None]
                for episode in judged:
                    assert 0 <= episode["boundary"] < episode["n_steps"]
                    assert len(episode["windows"][name]) <= 3
                any_of_3.append(np.mean([any(e["hits"][name]) for e in judged]) if judged else None)
            found = results["signal_check"][task]["hit_rates"][name]["any_of_3"]["values"]
            assert found == pytest.approx([v for v in any_of_3 if v is not None])
