"""Against the real parts: the Valve simulation and scripted expert, a migrated SQLite database, the CLI."""

from __future__ import annotations

import json

import numpy as np
from synthetic_episodes import reach_episodes
from typer import Typer
from typer.testing import CliRunner

from vrdagger.policy import cli
from vrdagger.policy.checkpoint import load_policy
from vrdagger.policy.evaluation import EvaluationOptions, evaluate
from vrdagger.policy.mc_dropout import MCDropoutScorer
from vrdagger.policy.sim_adapter import sanitize_actions
from vrdagger.policy.training import train


def test_expert_demos_have_policy_fields(tiny_valve):
    _, demos = tiny_valve
    assert len(demos.episodes) == 4 and len(demos.seeds) == 4
    ep = demos.episodes[0]
    assert ep["proprio"].shape[1] == 12 + 9 and ep["action"].shape[1] == 12 + 9
    assert len(ep["proprio"]) == len(ep["action"]) == len(ep["object"])


def test_batched_evaluation_one_policy_call_per_chunk(tiny_valve):
    result, _ = tiny_valve
    policy = load_policy(result.final_checkpoint)
    calls = []
    original = policy.select_actions

    def counting(obs, **kw):
        calls.append(obs["proprio"].shape[0])
        return original(obs, **kw)

    policy.select_actions = counting
    ev = evaluate(policy, EvaluationOptions("valve", n_episodes=6, num_envs=3, nthread=1), time_limit=1.2)
    r = ev.results["default"]
    assert r.n_episodes == 6 and len(r.success) == 6 and r.seeds == list(range(1_000_000, 1_000_006))
    assert 0.0 <= r.success_rate <= 1.0 and r.subtask_rate >= r.success_rate
    assert r.policy_calls == len(calls) and max(calls) == 3  # one batched call for the 3 envs
    assert r.policy_calls <= 2 * 3  # 24 control steps / 8 actions per chunk, two batches
    assert json.dumps(ev.to_dict())


def test_sanitize_actions_repairs_degenerate_rotations():
    a = np.zeros((2, 12 + 9))
    a[1, 12 + 3 :] = [2, 0, 0, 0, 3, 0]
    out = sanitize_actions(a, 12)
    np.testing.assert_allclose(out[0, 15:], [1, 0, 0, 0, 1, 0])
    np.testing.assert_allclose(out[1, 15:], [1, 0, 0, 0, 1, 0])


def test_training_progress_reaches_the_database(tmp_path, tiny):
    from vrdagger.data.database import Database
    from vrdagger.data.migrate import upgrade
    from vrdagger.data.models import Checkpoint, Evaluation, TrainingRun
    from vrdagger.policy.tracking import DatabaseProgress, record_evaluation

    url = f"sqlite:///{tmp_path / 'db.sqlite'}"
    upgrade(url)
    db = Database(url)
    tracker = DatabaseProgress(db, "run1", tmp_path, min_interval_s=0.0)
    result = train(
        tiny.replace(epochs=3, checkpoint_every=2), reach_episodes(4), tmp_path / "runs" / "run1", callbacks=[tracker]
    )
    tracker.finish()
    with db.session() as s:
        run = s.get(TrainingRun, "run1")
        assert run is not None
        assert run.status == "done" and run.progress == 1.0
        assert [p["epoch"] for p in run.curve] == [1, 2, 3] and run.curve[-1]["loss"] == result.loss_history[-1]
        rows = s.query(Checkpoint).filter_by(training_run_id="run1").order_by(Checkpoint.epoch).all()
        assert [(r.epoch, r.path) for r in rows] == [
            (2, "runs/run1/last.pt"),
            (3, "runs/run1/last.pt"),
            (3, "runs/run1/policy.pt"),
        ]

    class Fake:  # an EvaluationResult-shaped object is all record_evaluation reads
        results = {
            "default": type(
                "R",
                (),
                {
                    "n_episodes": 5,
                    "success_rate": 0.4,
                    "subtask_rate": 0.6,
                    "completion_time_mean": 1.5,
                    "seeds": [1, 5],
                },
            )()
        }

    assert tracker.final_checkpoint_id is not None
    ids = record_evaluation(db, tracker.final_checkpoint_id, "valve", Fake())
    with db.session() as s:
        ev = s.get(Evaluation, ids[0])
        assert ev is not None
        assert ev.success_rate == 0.4 and ev.subtask_success["rate"] == 0.6
    db.dispose()


def _app() -> Typer:
    app = Typer()
    app.command("train")(cli.train)
    app.command("evaluate")(cli.evaluate)
    app.command("score")(cli.score)
    return app


def test_cli_train_score_and_bad_input(tmp_path):
    runner = CliRunner()
    files = []
    for i, ep in enumerate(reach_episodes(3)):
        np.savez(tmp_path / f"ep{i}.npz", allow_pickle=True, **ep)  # the default, named so that **ep cannot fill it
        files += ["--episode", str(tmp_path / f"ep{i}.npz")]
    res = runner.invoke(
        _app(),
        [
            "train",
            *files,
            "--preset",
            "tiny",
            "--epochs",
            "1",
            "--run-dir",
            str(tmp_path / "run"),
            "--data-dir",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 0, res.output
    ckpt = json.loads(res.stdout.strip().splitlines()[-1])["checkpoint"]
    res = runner.invoke(_app(), ["score", str(tmp_path / "ep0.npz"), "--checkpoint", ckpt, "--data-dir", str(tmp_path)])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["steps"] == 24 and 1 <= len(out["peaks"]) <= 2  # peaks at least 20 steps apart
    assert len(json.loads((tmp_path / "uncertainty" / "ep0.json").read_text())["trace"]) == 24

    bad = dict(reach_episodes(1)[0])
    bad["action"] = bad["action"][:, :1]
    np.savez(tmp_path / "bad.npz", allow_pickle=True, **bad)
    res = runner.invoke(
        _app(),
        [
            "train",
            *files,
            "--episode",
            str(tmp_path / "bad.npz"),
            "--preset",
            "tiny",
            "--run-dir",
            str(tmp_path / "run2"),
        ],
    )
    assert res.exit_code == 1 and "episode 3: 'action' has per-step shape" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    res = runner.invoke(_app(), ["train", *files[:2], "--preset", "tiny", "--run-dir", str(tmp_path / "run3")])
    assert res.exit_code == 1 and "at least 2 are needed" in res.stderr
    res = runner.invoke(
        _app(), ["train", *files, "--preset", "tiny", "--set", "down_dims=[8,16]", "--run-dir", str(tmp_path / "run")]
    )
    assert res.exit_code == 1 and "incompatible" in res.stderr and "down_dims" in res.stderr
    res = runner.invoke(_app(), ["evaluate", str(tmp_path / "ep0.npz")])
    assert res.exit_code == 1 and "not a readable checkpoint" in res.stderr
    res = runner.invoke(_app(), ["train", "--preset", "huge"])
    assert res.exit_code == 1 and "unknown preset" in res.stderr


def test_scoring_a_valve_demo(tiny_valve):
    result, demos = tiny_valve
    trace = MCDropoutScorer(load_policy(result.final_checkpoint)).score_episode(demos.episodes[0])
    assert trace.shape == (len(demos.episodes[0]["action"]),) and np.all(np.isfinite(trace))
