"""What a run's numbers show, as sentences computed from the collected results (`results.collect`)."""

from __future__ import annotations

from vrdagger.experiment.plan import bc_name, round_name
from vrdagger.experiment.presets import ExperimentPreset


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
    lines += _completion_times(results, preset)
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
    lines += _where_corrections_started(results, preset)
    for task, methods in results["collection_time"].items():
        for method in preset.methods:
            for index, got in methods.get(method, {}).get("corrections_per_round", {}).items():
                short = {seed: n for seed, n in got["by_seed"].items() if n < got["budget"]}
                if short:
                    taken = ", ".join(f"{n} (seed {seed})" for seed, n in short.items())
                    lines.append(
                        f"{task}: {method}'s round {index} took {taken} of its {got['budget']} corrections: the "
                        f"policy failed too rarely on Default within {preset.max_batches} batches of "
                        f"{preset.rollouts_per_batch} rollouts, so the round closed early and retrained on those "
                        f"(its row in Table I has that many corrections, not {got['budget']})."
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


def _where_corrections_started(results: dict, preset: ExperimentPreset) -> list[str]:
    """The phases the synthetic operator's corrections carried on from, most frequent first, with their length."""
    lines = []
    for task, methods in results["collection_time"].items():
        for method in preset.methods:
            starts = methods.get(method, {}).get("takeover_starts", {})
            if not starts.get("seeds"):
                continue
            phases = sorted(starts["phases"].items(), key=lambda item: -item[1]["corrections"])
            parts = ", ".join(
                f"{phase} {100 * p['share']:.0f} % (median {p['median_steps']:g} steps)" for phase, p in phases
            )
            lines.append(
                f"{task}: {method}'s corrections carried on from {parts} "
                f"({starts['seeds']} of {len(preset.seeds)} seeds recorded where they started)."
            )
    return lines


def _completion_times(results: dict, preset: ExperimentPreset) -> list[str]:
    """Where a method's successful episodes got slower round after round (beyond the seed spread): a failure mode
    the success rate alone hides, and a trace of what the corrections taught."""
    lines = []
    base = bc_name(preset.base_demos)
    for task, by_difficulty in results["table_one"].items():
        for difficulty, rows in by_difficulty.items():
            for method in preset.methods:
                chain = [base, *(round_name(method, k) for k in preset.rounds)]
                times = [rows.get(model, {}).get("completion_time", {}) for model in chain]
                if any(t.get("mean") is None for t in times):
                    continue
                slower = times[-1]["mean"] - times[0]["mean"]
                if slower <= max(times[-1]["std"] or 0.0, times[0]["std"] or 0.0):
                    continue
                steps = " -> ".join(f"{rows[m]['label']} {t['mean']:.2f} s" for m, t in zip(chain, times, strict=True))
                lines.append(
                    f"{task} {difficulty}: {method}'s successful episodes took longer as its corrections were added "
                    f"({steps}): the retrained policies move more slowly or hesitate where BC base did not."
                )
    return lines
