"""`vrdagger train | evaluate | score`: plain typer-annotated functions; the main CLI registers them.

Bad input (a dataset that does not fit, an incompatible or unreadable checkpoint, an unknown preset or field)
exits with code 1 and one line on stderr saying what was wrong. Long jobs show tqdm progress bars on stderr.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from vrdagger.policy.configuration_diffusion import ConfigError, DiffusionConfig

# torch is imported inside the commands, so that registering them keeps `vrdagger --help` fast; every error
# type below that is not a builtin subclasses ValueError (ConfigError, DatasetError, CheckpointError)
BAD_INPUT = (ConfigError, ValueError, KeyError, FileNotFoundError)


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code=1)


def _message(error: Exception) -> str:
    """One line; a KeyError's message without the quotes its str() adds."""
    text = str(error.args[0]) if isinstance(error, KeyError) and error.args else str(error)
    return " ".join(text.split())


def _parse_overrides(items: list[str] | None) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            _fail(f"--set expects FIELD=VALUE, got {item!r}")
        key, raw = item.split("=", 1)
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        out[key.strip()] = tuple(value) if isinstance(value, list) else value
    return out


def _data_dir(data_dir: Path | None) -> Path:
    if data_dir is not None:
        return data_dir
    from vrdagger.settings import get_settings

    return get_settings().data_dir


def load_episode_file(path: Path) -> dict:
    """An episode saved as .npz with the policy's field names (proprio, object, action, image.<cam>)."""
    import numpy as np

    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def train(
    task: Annotated[str, typer.Option(help="task: valve | drawer | pan")] = "valve",
    demos: Annotated[int, typer.Option(help="scripted-expert demonstrations to collect and train on")] = 50,
    episode: Annotated[list[str] | None, typer.Option(
        help="train on these store episode ids or .npz files instead of scripted demos (repeatable)")] = None,
    preset: Annotated[str, typer.Option(help="cpu-small | cpu-small-rgb | paper | tiny")] = "cpu-small",
    epochs: Annotated[int | None, typer.Option(help="override the preset's epochs")] = None,
    seed: Annotated[int, typer.Option(help="training seed (and demo seeds from it)")] = 0,
    set_: Annotated[list[str] | None, typer.Option("--set", help="config FIELD=VALUE (repeatable)")] = None,
    run_dir: Annotated[Path | None, typer.Option(help="default DATA_DIR/runs/<task>-<preset>-s<seed>")] = None,
    resume: Annotated[bool, typer.Option(help="continue from RUN_DIR/last.pt when it exists")] = True,
    data_dir: Annotated[Path | None, typer.Option(help="episode store root (default DATA_DIR)")] = None,
) -> None:
    """Train a diffusion policy (resumes from the run directory's last checkpoint)."""
    from vrdagger.policy.training import train as train_policy

    try:
        overrides = _parse_overrides(set_)
        if epochs is not None:
            overrides["epochs"] = epochs
        config = DiffusionConfig.preset(preset, seed=seed, **overrides)
        episodes = _episodes(task, demos, episode, seed, config, data_dir)
        root = _data_dir(data_dir)
        run_dir = run_dir or root / "runs" / f"{task}-{preset}-s{seed}"
        result = train_policy(config, episodes, run_dir, resume=resume, progress_bar=True,
                              meta={"task": task, "seed": seed, "preset": preset})
    except BAD_INPUT as error:
        _fail(_message(error))
    typer.echo(json.dumps({"checkpoint": str(result.final_checkpoint), "epochs": result.epochs,
                           "steps": result.steps, "resumed_from_epoch": result.resumed_from_epoch,
                           "final_loss": result.loss_history[-1] if result.loss_history else None,
                           "samples_per_s": round(result.samples_per_s, 1)}))


def _episodes(task, demos, episode_ids, seed, config, data_dir):
    if episode_ids:
        from vrdagger.policy.store_adapter import episode_from_store

        out = []
        for item in episode_ids:
            if item.endswith(".npz"):
                out.append(load_episode_file(Path(item)))
            else:
                out.append(episode_from_store(_data_dir(data_dir), item, task)[0])
        return out
    from vrdagger.policy.demos import collect_expert_demos

    cameras = ("wrist", "external") if config.uses_images else ()
    typer.echo(f"collecting {demos} scripted-expert demonstrations on {task} ...", err=True)
    return collect_expert_demos(task, demos, seed=seed, cameras=cameras).episodes


def evaluate(
    checkpoint: Annotated[Path, typer.Argument(help="policy checkpoint (policy.pt or last.pt)")],
    task: Annotated[str, typer.Option()] = "valve",
    episodes: Annotated[int, typer.Option(help="episodes per difficulty")] = 100,
    difficulty: Annotated[list[str] | None, typer.Option(help="default | hard (repeatable)")] = None,
    seed: Annotated[int, typer.Option(help="first episode seed")] = 1_000_000,
    num_envs: Annotated[int, typer.Option(help="parallel simulations")] = 256,
    nthread: Annotated[int, typer.Option(help="simulation threads (0: all cores)")] = 0,
    ddim_steps: Annotated[int | None, typer.Option(help="override the DDIM steps")] = None,
    out: Annotated[Path | None, typer.Option(help="write the full result as JSON")] = None,
) -> None:
    """Roll a policy out on N episodes per difficulty (batched) and report success / subtask / time."""
    from tqdm import tqdm

    from vrdagger.policy.checkpoint import load_policy
    from vrdagger.policy.evaluation import evaluate as run_evaluation

    difficulties = difficulty or ["default"]
    try:
        policy = load_policy(checkpoint)
        bar = tqdm(total=episodes * len(difficulties), desc="evaluate", unit="episode")

        def progress(done: int, total: int) -> None:
            bar.update(done - bar.n)

        result = run_evaluation(policy, task, episodes, difficulties, seed=seed, num_envs=num_envs,
                                nthread=nthread, num_inference_steps=ddim_steps, progress=progress)
        bar.close()
    except BAD_INPUT as error:
        _fail(_message(error))
    if out is not None:
        out.write_text(json.dumps(result.to_dict(), indent=1))
    typer.echo(json.dumps(result.summary()))


def score(
    episode: Annotated[str, typer.Argument(help="store episode id, or an .npz episode file")],
    checkpoint: Annotated[Path, typer.Option(help="policy checkpoint")],
    task: Annotated[str | None, typer.Option(help="task (default: from the episode's metadata)")] = None,
    passes: Annotated[int | None, typer.Option(help="MC-dropout passes N (default: the config's, 10)")] = None,
    over: Annotated[str | None, typer.Option(help="first | chunk")] = None,
    sampler_noise: Annotated[bool, typer.Option(help="a fresh initial noise per pass")] = False,
    peaks: Annotated[int, typer.Option(help="report the K highest peaks")] = 3,
    seed: Annotated[int, typer.Option()] = 0,
    data_dir: Annotated[Path | None, typer.Option(help="episode store root (default DATA_DIR)")] = None,
) -> None:
    """MC-dropout uncertainty trace u_t of one episode; stored beside it (DATA_DIR/uncertainty/<id>.json)."""
    from tqdm import tqdm

    from vrdagger.data.store import StoreError
    from vrdagger.policy.checkpoint import load_policy
    from vrdagger.policy.mc_dropout import MCDropoutScorer
    from vrdagger.policy.store_adapter import episode_from_store, write_trace

    try:
        policy = load_policy(checkpoint)
        scorer = MCDropoutScorer(policy, passes, over, sampler_noise or None, seed=seed)
        root = _data_dir(data_dir)
        if episode.endswith(".npz"):
            fields, episode_id = load_episode_file(Path(episode)), Path(episode).stem
        else:
            fields, episode_id = episode_from_store(root, episode, task)[0], episode
        bar = tqdm(total=len(fields["proprio"]), desc="score", unit="step")
        trace = scorer.score_episode(fields, progress=lambda i, n: bar.update(i - bar.n))
        bar.close()
    except (*BAD_INPUT, StoreError) as error:
        _fail(_message(error))
    from vrdagger.policy.peaks import top_peaks

    top = top_peaks(trace, peaks)
    path = write_trace(root, episode_id, trace, {"checkpoint": str(checkpoint), "n_passes": scorer.n_passes,
                                                 "over": scorer.over, "sampler_noise": scorer.sampler_noise,
                                                 "peaks": top})
    typer.echo(json.dumps({"episode": episode_id, "steps": len(trace), "mean": float(trace.mean()),
                           "max": float(trace.max()), "peaks": top, "trace": str(path)}))
