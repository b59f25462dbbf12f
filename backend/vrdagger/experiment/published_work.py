"""A run's finished work kept beside its report (and so in git), so that a run outlives the machine it ran on.

A run directory (var/experiment/<preset>) holds checkpoints, episode stores and databases: far too large for git,
and gone with the checkout. What a later session needs to continue, and what the report is written from, is
small: the results of finished jobs. Work is published by
*unit*, the jobs that share data nobody else reads:

    calibrate/<task>                              its own unit
    demos/<task>/s<seed>                          the cell's demonstrations
    train + evaluate .../bc<n>/s<seed>            one BC model and its evaluation
    rounds + evaluate .../<method>(-r<k>)/s<seed> one method chain and its rounds' evaluations (Corrective's
        + signal/<task>/s<seed>                   with the signal check, which reads the chain's database)

A unit is published once all its jobs are done, carrying what the report would otherwise read from the
databases (each chain's `figures`, each signal episode's `trace`, the demonstrations' `digest`). Two things
cross units, and both are regenerated rather than kept in git: the chains roll out BC base, whose weights (6 MB)
are not published, so a run continued on a new machine trains BC base again while a chain of its cell is left
(`_needs_weights`; on one machine one thread and the same demos give the same model, on another CPU's floating
point maybe not, so `publish` replaces the published result); and BC and the chains train on the cell's
demonstrations, which that run records again (the synthetic operator is deterministic on one machine:
`Runner.demos_of` checks the digest).
`seed_run` copies what is published into a run directory that lacks it: a new checkout continues at the first
unpublished unit, and a unit that was half done when the last machine went away is run again whole.

Runs of different cells may publish to one directory side by side (`--seeds 0` and `--seeds 1`, one core each,
each with its own run directory): results are per unit, and run.json keeps every run's continuation.

    <results>/run.json       the run's configuration and code versions (`RunDir.begin` appends each continuation)
    <results>/ranges.json    the range overlay the calibrations chose
    <results>/jobs/...       finished units' job results, as in the run directory
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

from vrdagger.experiment.plan import Job, bc_name
from vrdagger.experiment.presets import ExperimentPreset
from vrdagger.experiment.run_state import RunDir, write_json

_SEED_PART = re.compile(r"^s(\d+)$")
Unit = tuple[str, str, int | None]  # (what: calibrate | demos | bc<n> | <method>, task, seed)


def unit_of(key: str) -> Unit | None:
    """The unit a result key belongs to (None: a run's own bookkeeping, never published)."""
    parts = key.split("/")
    if parts[0] == "calibrate" and len(parts) == 2:
        return "calibrate", parts[1], None
    seed = _SEED_PART.match(parts[-1]) if len(parts) >= 3 else None
    if seed is None:
        return None
    kind, task, number = parts[0], parts[1], int(seed.group(1))
    if kind == "demos":
        return "demos", task, number
    if kind == "signal":
        return "corrective", task, number
    if kind in ("train", "evaluate", "rounds") and len(parts) == 4:
        return parts[2].split("-r")[0], task, number  # bc50 | hil-r2 -> hil | corrective
    return None


def finished_units(run: RunDir, jobs: list[Job]) -> set[Unit]:
    units: dict[Unit, bool] = {}
    for job in jobs:
        unit = unit_of(job.key)
        if unit is not None:
            units[unit] = units.get(unit, True) and run.result(job.key) is not None
    return {unit for unit, done in units.items() if done}


def _with_unit_data(run: RunDir, preset: ExperimentPreset, key: str, result: dict[str, Any]) -> dict[str, Any]:
    """The result with what the report (or a later run) reads from the unit's databases and stores, read now."""
    from vrdagger.experiment.demonstrations import demos_digest
    from vrdagger.experiment.plots import stored_trace
    from vrdagger.experiment.results import chain_figures

    kind = key.split("/")[0]
    if kind == "demos" and "digest" not in result:
        result = {**result, "digest": demos_digest(run.place(result["place"]), result["episodes"])}
    if kind == "rounds" and "figures" not in result:
        method = key.split("/")[2]
        result = {**result, "figures": chain_figures(run, result["place"], method, max(preset.rounds))}
    if kind == "signal":
        task, seed = key.split("/")[1], key.split("/")[2]
        chain = run.result(f"rounds/{task}/corrective/{seed}") or {}
        episodes = [
            e if "trace" in e or e.get("boundary") is None else {**e, "trace": stored_trace(run, chain, e)}
            for e in result.get("episodes", [])
        ]
        result = {**result, "episodes": episodes}
    return result


def publish(run: RunDir, preset: ExperimentPreset, jobs: list[Job], results_dir: Path) -> int:
    """Publish every finished unit's results that the results directory does not hold as they are; returns how many
    result files were written. A result the run was seeded with is the published one; one that differs, the run
    made itself: BC base trained and evaluated again, or the demonstrations recorded again, on a machine whose
    floating point gave other demos (the same lengths, another digest). That one replaces the published result, so
    the table's BC base is the model the cell's chains start from."""
    units = finished_units(run, jobs)
    written = 0
    for path in sorted((run.root / "jobs").rglob("*.json")):
        key = path.relative_to(run.root / "jobs").with_suffix("").as_posix()
        target = results_dir / "jobs" / f"{key}.json"
        if unit_of(key) not in units or (target.is_file() and _same_json(target, path)):
            continue
        result = _with_unit_data(run, preset, key, json.loads(path.read_text()))
        write_json(path, result)  # the run directory reads the same as what is published
        write_json(target, result)
        written += 1
    if (run.root / "ranges.json").is_file():
        publish_ranges(run.root / "ranges.json", results_dir / "ranges.json")
    if run.config_path.is_file():
        write_json(results_dir / "run.json", _merged_config(run.config(), results_dir / "run.json"))
    return written


def publish_ranges(ours: Path, published: Path) -> None:
    """The published range overlay with this run's tasks put in: runs side by side calibrate different tasks (each
    run's overlay holds the tasks it calibrated or was seeded with), so a copy would drop the others' scales."""
    from vrdagger.sim.tasks.ranges import check_overlay, write_overlay

    theirs = check_overlay(json.loads(published.read_text())) if published.is_file() else {}
    write_overlay(published, {**theirs, **check_overlay(json.loads(ours.read_text()))})


def published_units(results_dir: Path) -> set[Unit]:
    """The units with a result published (a unit is published whole, so one result names it)."""
    jobs = results_dir / "jobs"
    keys = (p.relative_to(jobs).with_suffix("").as_posix() for p in jobs.rglob("*.json")) if jobs.is_dir() else ()
    return {unit for key in keys if (unit := unit_of(key)) is not None}


def _merged_config(config: dict[str, Any], published: Path) -> dict[str, Any]:
    """The run's configuration with the continuations of every run that published there: runs of other cells,
    side by side from one published start, each add their own (code version and command) and keep the others'."""
    if not published.is_file():
        return config
    theirs = json.loads(published.read_text()).get("continued", [])
    ours = config.get("continued", [])
    merged = {(c["at"], c["command"]): c for c in [*theirs, *ours]}
    return {**config, "continued": [merged[k] for k in sorted(merged)]}


def _needs_weights(results_dir: Path) -> set[str]:
    """Keys of BC base units whose weights a new run would need but git does not carry (6 MB each): a cell with
    a method chain left to run. They are not seeded, so the new run trains BC base again and evaluates it again
    (the same model on the same machine; on another, the new evaluation replaces the published one: `publish`)."""
    config = results_dir / "run.json"
    if not config.is_file():
        return set()
    preset = json.loads(config.read_text())["preset"]
    base, done = bc_name(preset["base_demos"]), published_units(results_dir)
    cells = {(task, seed) for what, task, seed in done if what == base}
    return {
        f"{kind}/{task}/{base}/s{seed}"
        for task, seed in cells
        if not all((method, task, seed) in done for method in preset["methods"])
        for kind in ("train", "evaluate")
    }


def _same_json(a: Path, b: Path) -> bool:
    return json.loads(a.read_text()) == json.loads(b.read_text())


def seed_run(run: RunDir, results_dir: Path, to_continue: bool = True) -> int:
    """Copy what is published into the run directory where it is missing; returns how many results it copied.
    A run to continue leaves out BC base of a cell whose chains are still to run (`_needs_weights`: it trains it
    again); a report (`to_continue` false) takes everything published."""
    published = results_dir / "jobs"
    if not published.is_dir():
        return 0
    for name in ("run.json", "ranges.json"):
        if (results_dir / name).is_file() and not (run.root / name).is_file():
            run.root.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(results_dir / name, run.root / name)
    skipped = _needs_weights(results_dir) if to_continue else set()
    copied = 0
    for path in sorted(published.rglob("*.json")):
        key = path.relative_to(published).with_suffix("").as_posix()
        if run.result_path(key).is_file() or key in skipped:
            continue
        run.result_path(key).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, run.result_path(key))
        copied += 1
    return copied
