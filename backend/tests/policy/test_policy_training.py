"""Training: determinism per seed, resume after a kill, checkpoint compatibility, progress callbacks."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch
from synthetic_episodes import reach_episodes

from vrdagger.policy.checkpoint import CheckpointError, load_checkpoint, load_policy, save_checkpoint
from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.training import LAST, TrainingCallback, train

HERE = Path(__file__).parent


def _weights(path) -> dict[str, torch.Tensor]:
    return load_checkpoint(path)["model"]


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_same_seed_same_weights_other_seed_other_weights(tmp_path, tiny):
    episodes = reach_episodes(4)
    cfg = tiny.replace(epochs=2)
    a = train(cfg, episodes, tmp_path / "a", resume=False)
    b = train(cfg, episodes, tmp_path / "b", resume=False)
    c = train(cfg.replace(seed=1), episodes, tmp_path / "c", resume=False)
    assert a.loss_history == b.loss_history
    assert _same(_weights(a.final_checkpoint), _weights(b.final_checkpoint))
    assert not _same(_weights(a.final_checkpoint), _weights(c.final_checkpoint))


CHILD = textwrap.dedent("""
    import os, signal, sys
    import torch
    sys.path.insert(0, {here!r})
    from synthetic_episodes import reach_episodes
    from vrdagger.policy.configuration_diffusion import DiffusionConfig
    from vrdagger.policy.training import TrainingCallback, train
    torch.set_num_threads(1)

    class Kill(TrainingCallback):
        def on_checkpoint(self, path, epoch, step, loss, final):
            if epoch == 2:
                os.kill(os.getpid(), signal.SIGKILL)  # no cleanup, no final checkpoint

    cfg = DiffusionConfig.preset("tiny", epochs=4, checkpoint_every=2)
    train(cfg, reach_episodes(4), {run!r}, callbacks=[Kill()])
""")


def test_killed_training_resumes_from_the_last_checkpoint_to_the_same_result(tmp_path):
    run = tmp_path / "killed"
    proc = subprocess.run(
        [sys.executable, "-c", CHILD.format(here=str(HERE), run=str(run))], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert (run / LAST).exists() and not (run / "policy.pt").exists()
    assert load_checkpoint(run / LAST)["epoch"] == 2

    cfg = DiffusionConfig.preset("tiny", epochs=4, checkpoint_every=2)
    resumed = train(cfg, reach_episodes(4), run)
    straight = train(cfg, reach_episodes(4), tmp_path / "straight")
    assert resumed.resumed_from_epoch == 2 and straight.resumed_from_epoch == 0
    assert resumed.steps == straight.steps and resumed.epochs == 4
    assert resumed.loss_history == straight.loss_history
    assert _same(_weights(resumed.final_checkpoint), _weights(straight.final_checkpoint))
    assert _same(load_checkpoint(resumed.final_checkpoint)["ema"], load_checkpoint(straight.final_checkpoint)["ema"])


def test_a_finished_run_resumes_to_more_epochs(tmp_path, tiny):
    episodes = reach_episodes(4)
    first = train(tiny.replace(epochs=2), episodes, tmp_path)
    more = train(tiny.replace(epochs=3), episodes, tmp_path)
    assert more.resumed_from_epoch == 2 and more.epochs == 3 and more.steps == first.steps * 3 // 2


def test_incompatible_checkpoint_is_refused_with_the_differences(tmp_path, tiny):
    episodes = reach_episodes(4)
    result = train(tiny.replace(epochs=1), episodes, tmp_path)
    other = tiny.replace(down_dims=(8, 16), unet_dropout=0.25)
    with pytest.raises(CheckpointError) as err:
        load_policy(result.final_checkpoint, other)
    message = str(err.value)
    assert "down_dims: [16, 32] != [8, 16]" in message and "unet_dropout: 0.1 != 0.25" in message
    with pytest.raises(CheckpointError, match="down_dims"):
        train(other.replace(epochs=2), episodes, tmp_path)  # resume into another architecture
    wider = [dict(ep, proprio=ep["proprio"].repeat(2, axis=1)) for ep in episodes]
    with pytest.raises(CheckpointError, match="proprio_dim: 2 != 4"):
        train(tiny.replace(epochs=2), wider, tmp_path)
    # inference knobs may differ
    assert load_policy(result.final_checkpoint, tiny.replace(num_inference_steps=2, epochs=99)).config.epochs == 99


def test_unreadable_checkpoints_are_refused(tmp_path):
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "junk.pt")
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        load_checkpoint(tmp_path / "missing.pt")
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="not a vrdagger"):
        load_checkpoint(tmp_path / "other.pt")
    save_checkpoint(tmp_path / "v.pt", {})
    assert load_checkpoint(tmp_path / "v.pt")["version"] == 1
    assert not list(tmp_path.glob(".v*tmp*")), "the temporary is left beside the checkpoint"


def test_progress_callbacks_and_history(tmp_path, tiny):
    events = []

    class Record(TrainingCallback):
        def on_start(self, run_dir, config, resumed_from_epoch, total_epochs, dataset):
            events.append(("start", resumed_from_epoch, total_epochs, dataset["episodes"]))

        def on_epoch(self, report):
            events.append(("epoch", report.epoch, report.step, report.total_steps))

        def on_checkpoint(self, path, epoch, step, loss, final):
            events.append(("checkpoint", epoch, final, os.path.basename(path)))

    train(tiny.replace(epochs=3, checkpoint_every=2), reach_episodes(4), tmp_path, callbacks=[Record()])
    kinds = [e[0] for e in events]
    assert events[0] == ("start", 0, 3, 4)
    assert kinds.count("epoch") == 3 and events[-1] == ("checkpoint", 3, True, "policy.pt")
    assert ("checkpoint", 2, False, "last.pt") in events
    assert [e[3] for e in events if e[0] == "epoch"][0] == 9  # 3 epochs x ceil(96 / 32)
