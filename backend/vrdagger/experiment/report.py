"""The run's report: `write_report` writes the collected results (`results.collect`) as results.json, report.md
(the tables and what they show) and the plots, with the command that produced each file in COMMANDS.md beside them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from vrdagger.data.durable_files import write_text_atomic
from vrdagger.experiment.findings import findings
from vrdagger.experiment.presets import ExperimentPreset
from vrdagger.experiment.results import DIFFICULTIES, PARTS, collect, preset_of
from vrdagger.experiment.run_state import RunDir, write_json


def _pm(s: dict, digits: int = 1) -> str:
    if s["mean"] is None:
        return "-"
    return f"{s['mean']:.{digits}f} ± {s['std']:.{digits}f}" + ("" if s["n"] > 1 else f" (n={s['n']})")


def _row(*cells: object) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _table(*header: str) -> list[str]:
    return [_row(*header), _row(*["---"] * len(header))]


def _code(run: dict) -> str:
    """The commit the run started at and each one it was continued at (in order, repeats folded)."""

    def version(code: dict) -> str:
        return f"{(code.get('commit') or '?')[:7]}{' (dirty)' if code.get('dirty') else ''}"

    later = []
    for continued in run.get("continued", []):
        if not later or later[-1] != version(continued.get("code", {})):
            later.append(version(continued.get("code", {})))
    started = f"started at {version(run.get('code', {}))}"
    return started + (f", continued at {', '.join(later)}" if later else "")


def markdown(results: dict, preset: ExperimentPreset) -> str:
    out = [
        f"# Experiment results: preset `{preset.name}`",
        "",
        f"Jobs done: {results['jobs']['done']} of {results['jobs']['planned']}. Code: {_code(results['run'])}. "
        f"Every number below is read from this run's own files (`results.json` names "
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
                attempts = f"{figures['samples']} of {figures['attempts']} attempts"
                out.append(
                    _row(task, "BC demonstrations", _pm(figures["per_sample_s"], 2), *cells, attempts, "-", "-", "-")
                )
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
    out += _where_corrections_started(results)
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
                trials += f" (stopped: {c['stopped']})" if c.get("stopped") else ""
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


def _where_corrections_started(results: dict) -> list[str]:
    """The corrections by the phase the synthetic operator's expert carried on from, where chains recorded it."""
    recorded = [
        (task, method, starts)
        for task, methods in results["collection_time"].items()
        for method, figures in methods.items()
        if (starts := figures.get("takeover_starts")) and starts["seeds"]
    ]
    if not recorded:
        return []
    out = ["", "## Where the corrections started", ""]
    out += [
        "The phase the synthetic operator's expert carried on from at each takeover (`Expert.takeover_phase`) and"
        " the steps it recorded from there to the episode's end, over the seeds whose chains recorded it.",
        "",
    ]
    out += _table("task", "method", "seeds", "phase", "corrections", "share (%)", "median steps")
    for task, method, starts in recorded:
        for phase, p in starts["phases"].items():
            share = f"{100 * p['share']:.0f}"
            out.append(_row(task, method, starts["seeds"], phase, p["corrections"], share, f"{p['median_steps']:g}"))
    return out


def _runs_line(run: RunDir, preset_name: str, published: Path | None) -> str:
    """Which run made the results: the run directory's command, or for a published directory (its report is
    written from a temporary copy) every run that published there, as its run.json lists them."""
    config = run.config()
    if published is None:
        command = config.get("command") or f"vrdagger experiment run --preset {preset_name}"
        return f"The run itself: `{command}` (run directory `{run.root}`)."
    runs = 1 + len(config.get("continued", []))
    return (
        f"The runs themselves: {runs} runs and continuations published into `{published}`; `{published}/run.json`"
        f" lists each one's command and code version (the first: `{config.get('command')}`)."
    )


def write_report(run: RunDir, out_dir: Path, command: str, published: Path | None = None) -> dict[str, Any]:
    """`published`: the results directory `run` was seeded from (a report of published work)."""
    from vrdagger.experiment.plots import plot_all

    results = collect(run)
    preset = preset_of(run)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / "results.json", results)
    write_text_atomic(out_dir / "report.md", markdown(results, preset))
    written = plot_all(run, results, preset, out_dir)
    files = ["results.json", "report.md", *written]
    write_text_atomic(
        out_dir / "COMMANDS.md",
        "# How each file here was made\n\n| file | command |\n|---|---|\n"
        + "".join(f"| {f} | `{command}` |\n" for f in files)
        + f"\n{_runs_line(run, preset.name, published)}\n",
    )
    return results
