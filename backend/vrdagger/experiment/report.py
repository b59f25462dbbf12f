"""The run's results, read from its own files only: the job results (`jobs/*.json`) and the chains' databases.

`collect(run)` gathers every number (Table I, collection time per sample per method with its parts, where the
corrections went, the signal check, the calibration) into one dict, each group naming the files it came from;
`write_report` writes it as results.json, report.md (the tables and what they show) and the plots, with the
command that produced each file in COMMANDS.md beside them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy import select

from vrdagger.active.rounds import CORRECTION_KINDS
from vrdagger.data.models import CollectionTime, Episode, ReviewDecision, Round, Snippet
from vrdagger.experiment.plan import bc_name, build_plan, round_name
from vrdagger.experiment.presets import PAPER_BC50, ExperimentPreset
from vrdagger.experiment.run_state import RunDir, write_json
from vrdagger.operators.time_model import TimeModel

DIFFICULTIES = ("default", "hard")
PARTS = ("watching_s", "deciding_s", "aligning_s", "correcting_s")


def stats(values: list[float | None]) -> dict[str, Any]:
    """mean and sample std over seeds (values that are None are left out; n says how many remained)."""
    kept = [float(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    mean = float(np.mean(kept)) if kept else None
    std = float(np.std(kept, ddof=1)) if len(kept) > 1 else (0.0 if kept else None)
    return {"mean": mean, "std": std, "n": len(kept), "values": kept}


def preset_of(run: RunDir) -> ExperimentPreset:
    from vrdagger.experiment.presets import Calibration

    raw = dict(run.config()["preset"])
    raw["calibration"] = Calibration(**raw["calibration"])
    for key in ("tasks", "seeds", "demo_counts", "rounds", "methods"):
        raw[key] = tuple(raw[key])
    return ExperimentPreset(**raw)


def label(preset: ExperimentPreset, model: str) -> str:
    """Table I's row names: "BC 50", "Corrective 50 + 100"."""
    if model.startswith("bc"):
        return f"BC {model[2:]}"
    method, rounds = model.rsplit("-r", 1)
    name = {"corrective": "Corrective", "hil": "HIL"}[method]
    return f"{name} {preset.base_demos} + {int(rounds) * preset.corrections_per_round}"


def total_demos(preset: ExperimentPreset, model: str) -> int:
    if model.startswith("bc"):
        return int(model[2:])
    return preset.base_demos + int(model.rsplit("-r", 1)[1]) * preset.corrections_per_round


# ---- Table I ---------------------------------------------------------------------------------------------------
def table_one(run: RunDir, preset: ExperimentPreset) -> tuple[dict, list[str]]:
    table: dict[str, dict] = {}
    sources = []
    for task in preset.tasks:
        table[task] = {}
        for difficulty in DIFFICULTIES:
            rows = {}
            for model in preset.configurations:
                found = []
                for seed in preset.seeds:
                    key = f"evaluate/{task}/{model}/s{seed}"
                    result = run.result(key)
                    if result is not None:
                        found.append(result["difficulties"][difficulty])
                        sources.append(key)
                rows[model] = {
                    "label": label(preset, model),
                    "demos": total_demos(preset, model),
                    "success": stats([100 * r["success_rate"] for r in found]),
                    "subtask": stats([100 * r["subtask_rate"] for r in found]),
                    "completion_time": stats([r["completion_time_mean"] for r in found]),
                }
            table[task][difficulty] = rows
    return table, sorted(set(sources))


# ---- collection time and where the corrections went ---------------------------------------------------------
def chain_figures(run: RunDir, name: str, method: str, upto: int) -> dict[str, Any]:
    """One chain's operator time (per part) and what its reviews and corrections did, over rounds 1..upto."""
    model = TimeModel()
    place = run.place(name)
    with place.open_database() as database, database.session() as db:
        rounds = [r.id for r in db.scalars(select(Round).where(Round.index <= upto))]
        times = list(db.scalars(select(CollectionTime).where(CollectionTime.round_id.in_(rounds))))
        decisions = list(db.scalars(select(ReviewDecision).where(ReviewDecision.round_id.in_(rounds))))
        corrections = list(
            db.scalars(
                select(Episode).where(
                    Episode.round_id.in_(rounds),
                    Episode.kind.in_(CORRECTION_KINDS),
                    Episode.status == "finalised",
                    Episode.discarded.is_(False),
                )
            )
        )
        watching = 0.0
        for decision in decisions:
            rollout = db.get_one(Episode, decision.episode_id)
            if method == "hil":
                shown = rollout.n_steps / rollout.control_hz
            else:
                shown = sum(
                    s.window_steps / rollout.control_hz
                    for s in db.scalars(select(Snippet).where(Snippet.episode_id == rollout.id))
                )
            watching += shown / model.playback_rate
        parents = {c.parent_episode_id: db.get_one(Episode, c.parent_episode_id) for c in corrections}
        review = sum(t.review_s for t in times)
        aligning = sum(t.alignment_s for t in times)
        correcting = sum(t.correction_s for t in times)
        positions = [
            c.takeover_step / parents[c.parent_episode_id].n_steps for c in corrections if c.takeover_step is not None
        ]
        n = len(corrections)
        return {
            "samples": n,
            "reviews": len(decisions),
            "rejected": sum(d.decision == "rejected" for d in decisions),
            "total_s": review + aligning + correcting,
            "parts_total_s": {
                "watching_s": watching,
                "deciding_s": review - watching,
                "aligning_s": aligning,
                "correcting_s": correcting,
            },
            "gate_open_s": [t.alignment_s - model.reaction_s for t in times if t.alignment_s > 0],
            "corrections_succeeded": float(np.mean([bool(c.success) for c in corrections])) if n else None,
            "takeover_position": float(np.mean(positions)) if positions else None,
        }


def collection_time(run: RunDir, preset: ExperimentPreset) -> dict:
    out: dict[str, dict] = {}
    for task in preset.tasks:
        out[task] = {}
        gates: list[float] = []
        for method in preset.methods:
            per_seed = []
            for seed in preset.seeds:
                chain = run.result(f"rounds/{task}/{method}/s{seed}")
                if chain is not None:
                    per_seed.append(chain_figures(run, chain["place"], method, max(preset.rounds)))
            gates += [g for f in per_seed for g in f["gate_open_s"]]
            out[task][method] = {
                "per_sample_s": stats([f["total_s"] / f["samples"] if f["samples"] else None for f in per_seed]),
                "parts_per_sample_s": {
                    part: stats([f["parts_total_s"][part] / f["samples"] if f["samples"] else None for f in per_seed])
                    for part in PARTS
                },
                "samples": [f["samples"] for f in per_seed],
                "reviews": [f["reviews"] for f in per_seed],
                "rejected": [f["rejected"] for f in per_seed],
                "corrections_succeeded_pct": stats(
                    [None if f["corrections_succeeded"] is None else 100 * f["corrections_succeeded"] for f in per_seed]
                ),
                "takeover_position": stats([f["takeover_position"] for f in per_seed]),
                "source": "chain databases (CollectionTime, ReviewDecision, Snippet, Episode rows)",
            }
        out[task]["bc"] = bc_collection_time(run, preset, task, gates)
    return out


def bc_collection_time(run: RunDir, preset: ExperimentPreset, task: str, gates: list[float]) -> dict:
    """BC's demonstrations are scripted (not recorded through the teleop path), so their time is the time model's
    `demonstration`: the gate time measured in this task's takeovers, then the demonstration in real time."""
    means = [
        r["demo_steps_mean"]
        for seed in preset.seeds
        if (r := run.result(f"train/{task}/{bc_name(max(preset.demo_counts))}/s{seed}")) and r.get("demo_steps_mean")
    ]
    if not means:
        return {"modelled": True, "per_sample_s": stats([])}
    gate = float(np.mean(gates)) if gates else 0.0
    time = TimeModel().demonstration(gate, round(float(np.mean(means))), 20.0)
    return {
        "modelled": True,
        "per_sample_s": stats([time.total_s]),
        "parts_per_sample_s": {
            "watching_s": stats([0.0]),
            "deciding_s": stats([0.0]),
            "aligning_s": stats([time.aligning_s]),
            "correcting_s": stats([time.correcting_s]),
        },
    }


# ---- signal check and calibration ------------------------------------------------------------------------------
def signal(run: RunDir, preset: ExperimentPreset) -> dict:
    out = {}
    for task in preset.tasks:
        found = [r for seed in preset.seeds if (r := run.result(f"signal/{task}/s{seed}")) is not None]
        out[task] = {
            "seeds": len(found),
            "judged_episodes": [r["judged"] for r in found],
            "no_boundary": [r["no_boundary"] for r in found],
            "hit_rates": {
                name: {kind: stats([r["hit_rates"][name][kind] for r in found]) for kind in ("any_of_3", "per_window")}
                for name in ("mc_dropout", "random", "action_change")
            },
            "auroc_peak_uncertainty": stats([r["auroc_peak_uncertainty"] for r in found]),
        }
    return out


def calibration(run: RunDir, preset: ExperimentPreset) -> dict:
    out = {}
    for task in preset.tasks:
        found = run.result(f"calibrate/{task}")
        if found is not None:
            out[task] = found["difficulties"]
    return out


def collect(run: RunDir) -> dict[str, Any]:
    preset = preset_of(run)
    jobs = build_plan(preset)
    done = [j.key for j in jobs if run.result(j.key) is not None]
    table, sources = table_one(run, preset)
    return {
        "preset": preset.name,
        "run": run.config(),
        "jobs": {"planned": len(jobs), "done": len(done)},
        "models": {m: label(preset, m) for m in preset.configurations},
        "table_one": table,
        "table_one_sources": sources,
        "collection_time": collection_time(run, preset),
        "signal_check": signal(run, preset),
        "calibration": calibration(run, preset),
        "paper_bc50": {t: PAPER_BC50[t] for t in preset.tasks},
    }


# ---- writing ---------------------------------------------------------------------------------------------------
def _pm(s: dict, digits: int = 1) -> str:
    if s["mean"] is None:
        return "-"
    return f"{s['mean']:.{digits}f} ± {s['std']:.{digits}f}" + ("" if s["n"] > 1 else f" (n={s['n']})")


def findings(results: dict, preset: ExperimentPreset) -> list[str]:
    """What the numbers show, in sentences computed from them (no claim the numbers do not make)."""
    lines = []
    best_bc = bc_name(max(preset.demo_counts))
    for task, by_difficulty in results["table_one"].items():
        for difficulty, rows in by_difficulty.items():
            for method in preset.methods:
                model = round_name(method, max(preset.rounds))
                ours, bc = rows[model]["success"], rows[best_bc]["success"]
                if ours["mean"] is None or bc["mean"] is None:
                    continue
                delta = ours["mean"] - bc["mean"]
                spread = max(ours["std"] or 0.0, bc["std"] or 0.0)
                verdict = (
                    "beats" if delta > spread else ("is below" if delta < -spread else "is within the seed spread of")
                )
                lines.append(
                    f"{task} {difficulty}: {rows[model]['label']} {verdict} {rows[best_bc]['label']} "
                    f"({ours['mean']:.1f} vs {bc['mean']:.1f} %, difference {delta:+.1f} points, "
                    f"seed std up to {spread:.1f})."
                )
    for task, by_difficulty in results["table_one"].items():
        for difficulty, rows in by_difficulty.items():
            for model in (best_bc, round_name("corrective", max(preset.rounds))):
                if model not in rows:
                    continue
                success, subtask = rows[model]["success"]["mean"], rows[model]["subtask"]["mean"]
                if success is None or subtask is None or success >= 100:
                    continue
                late = max(0.0, subtask - success)
                lines.append(
                    f"{task} {difficulty}: {rows[model]['label']} fails {100 - success:.1f} % of episodes; "
                    f"{late:.1f} points of those after reaching the subtask (failed late), "
                    f"{100 - max(subtask, success):.1f} points never reaching it."
                )
    for task, methods in results["collection_time"].items():
        for method in preset.methods:
            figures = methods.get(method, {})
            succeeded, position = figures.get("corrections_succeeded_pct", {}), figures.get("takeover_position", {})
            if succeeded.get("mean") is not None and position.get("mean") is not None:
                lines.append(
                    f"{task}: {method}'s corrections: {succeeded['mean']:.0f} % ended in success; the takeovers came "
                    f"at {100 * position['mean']:.0f} % of the rollout on average "
                    f"({sum(figures['rejected'])} of {sum(figures['reviews'])} reviews rejected)."
                )
    for task, methods in results["collection_time"].items():
        c, h = methods.get("corrective", {}).get("per_sample_s", {}), methods.get("hil", {}).get("per_sample_s", {})
        if c.get("mean") and h.get("mean"):
            lines.append(
                f"{task}: Corrective needs {c['mean']:.1f} s per sample, HIL {h['mean']:.1f} s "
                f"({100 * (1 - c['mean'] / h['mean']):.0f} % less; paper: about 40 % less)."
            )
    for task, check in results["signal_check"].items():
        rates = check["hit_rates"]
        mc, rnd, act = (rates[k]["any_of_3"]["mean"] for k in ("mc_dropout", "random", "action_change"))
        if mc is not None:
            au = check["auroc_peak_uncertainty"]["mean"]
            lines.append(
                f"{task}: the MC-dropout windows hold the expert's boundary (or precede it within 1 s) in "
                f"{100 * mc:.0f} % of failed rollouts, random windows {100 * rnd:.0f} %, largest-action-change windows "
                f"{100 * act:.0f} %; AUROC of peak uncertainty for failure {('-' if au is None else f'{au:.2f}')}."
            )
    return lines


def _row(*cells: object) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _table(*header: str) -> list[str]:
    return [_row(*header), _row(*["---"] * len(header))]


def markdown(results: dict, preset: ExperimentPreset) -> str:
    code = results["run"]["code"]
    out = [
        f"# Experiment results: preset `{preset.name}`",
        "",
        f"Jobs done: {results['jobs']['done']} of {results['jobs']['planned']}. Code: {code.get('commit')} "
        f"(dirty: {code.get('dirty')}). Every number below is read from this run's own files (`results.json` names "
        f"them); mean ± std over seeds {', '.join(map(str, preset.seeds))} (n: the seeds with a result).",
        "",
        "## Table I",
        "",
    ]
    for task, by_difficulty in results["table_one"].items():
        out += [f"### {task}", ""]
        out += _table("method", "demos", "difficulty", "task success (%)", "subtask success (%)", "completion time (s)")
        for model in preset.configurations:
            for difficulty in DIFFICULTIES:
                r = by_difficulty[difficulty][model]
                out.append(
                    _row(
                        r["label"],
                        r["demos"],
                        difficulty,
                        _pm(r["success"]),
                        _pm(r["subtask"]),
                        _pm(r["completion_time"], 2),
                    )
                )
        out.append("")
    out += ["## Data-collection time per sample (s)", ""]
    out += _table(
        "task",
        "method",
        "per sample",
        *[p.removesuffix("_s") for p in PARTS],
        "samples",
        "reviews (rejected)",
        "corrections that succeeded (%)",
        "takeover at (share of rollout)",
    )
    for task, methods in results["collection_time"].items():
        for method, figures in methods.items():
            parts = figures.get("parts_per_sample_s", {})
            cells = [_pm(parts[p], 2) if p in parts else "-" for p in PARTS]
            if method == "bc":
                out.append(_row(task, "BC (modelled)", _pm(figures["per_sample_s"], 2), *cells, "-", "-", "-", "-"))
                continue
            out.append(
                _row(
                    task,
                    method,
                    _pm(figures["per_sample_s"], 2),
                    *cells,
                    figures["samples"],
                    f"{figures['reviews']} ({figures['rejected']})",
                    _pm(figures["corrections_succeeded_pct"], 0),
                    _pm(figures["takeover_position"], 2),
                )
            )
    out += ["", "## The uncertainty signal", ""]
    out += _table("task", "windows", "hit rate (any of 3)", "hit rate (per window)")
    for task, check in results["signal_check"].items():
        for name in ("mc_dropout", "random", "action_change"):
            r = check["hit_rates"][name]
            out.append(_row(task, name, _pm(r["any_of_3"], 2), _pm(r["per_window"], 2)))
        out.append(_row(task, "AUROC of peak uncertainty (failure)", _pm(check["auroc_peak_uncertainty"], 2), ""))
    if results["calibration"]:
        out += ["", "## Calibration of the initial-state ranges", ""]
        out += _table("task", "difficulty", "scale", "BC success (%)", "paper BC 50 (%)", "within 10 points", "trials")
        for task, by_difficulty in results["calibration"].items():
            for difficulty, c in by_difficulty.items():
                trials = ", ".join(f"{t['scale']:.2f}: {t['success']:.1f}" for t in c["trials"])
                out.append(
                    _row(
                        task,
                        difficulty,
                        f"{c['scale']:.3f}",
                        f"{c['success']:.1f}",
                        f"{c['target']:g}",
                        c["met"],
                        trials,
                    )
                )
    out += ["", "## What the numbers show", ""] + [f"- {line}" for line in findings(results, preset)]
    out += ["", "## Plots", ""]
    for name, caption in (
        ("success_vs_demos.png", "success vs demonstrations"),
        ("collection_time.png", "collection time per sample"),
        ("signal_trace.png", "a failed episode's trace"),
    ):
        out += [f"![{caption}]({name})", ""]
    return "\n".join(out) + "\n"


def write_report(run: RunDir, out_dir: Path, command: str) -> dict[str, Any]:
    from vrdagger.experiment.plots import plot_all

    results = collect(run)
    preset = preset_of(run)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / "results.json", results)
    (out_dir / "report.md").write_text(markdown(results, preset))
    written = plot_all(run, results, preset, out_dir)
    files = ["results.json", "report.md", *written]
    (out_dir / "COMMANDS.md").write_text(
        "# How each file here was made\n\n| file | command |\n|---|---|\n"
        + "".join(f"| {f} | `{command}` |\n" for f in files)
        + f"\nThe run itself: `{run.config().get('command') or 'vrdagger experiment run --preset ' + preset.name}` "
        f"(run directory `{run.root}`).\n"
    )
    return results
