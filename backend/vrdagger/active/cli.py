"""`vrdagger loop run | status | resume`: DAgger rounds in this process, stage by stage.

`run` opens the task's round (or takes up its open round when that one runs with the same settings) and drives
it through the functions the Celery workflow calls (`vrdagger_worker.tasks.rounds`), in the same order:

    rollouts (per retry unit of seeds)  ->  the review queue (`to_review`)  ->  scoring + media per failed
    rollout (`prepare_review`)  ->  the synthetic operator works the queue (`synthetic_round.operate`), or
    people do through the API  ->  a budget spent: retraining (`retraining.retrain`), then the next round

with a tqdm bar per stage on stderr and one summary line per round on stdout. A batch whose reviews spend no
budget is followed by the next batch of rollouts, at most `--max-batches` per command. Without `--synthetic`
the command stops once the review queue is prepared and says so; `resume` goes on after people reviewed it.

`resume` continues the task's open (or training) round with the settings stored on the round (`Round.config`,
its budgets): every stage is idempotent, so a resumed round re-runs the stage it stopped in and skips what is
done (rollouts stored for every seed of a unit, reviews whose trace and media are written, decided rollouts).
Which batch a round is at and the queue that batch offered are what the Celery workflow keeps in its messages;
here they are kept beside the data (`DATA_DIR/loop/<round id>.json`), so a resumed round reviews the queue it
was offered; a round with no such file (driven by the workflow before) is at its last rolled-out batch.

Bad input (an unknown task or method, a missing or unreadable checkpoint, a budget that is not positive, no
round to resume) and a stage that fails exit with code 1 and one line on stderr; Ctrl-C exits with 130 and
says how to resume.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer

from vrdagger.active.budgets import RoundBudgets
from vrdagger.active.exceptions import ActiveError
from vrdagger.active.loop_settings import LoopSettings
from vrdagger.data.models import METHODS
from vrdagger.data.paths import trace_path

if TYPE_CHECKING:  # the engine imports torch and MuJoCo: the commands import it when they run
    from vrdagger.active.synthetic_round import OperateReport
    from vrdagger.policy.jobs.place import DataPlace

loop_app = typer.Typer(
    help="The active loop: DAgger rounds (rollouts, review, corrections, retraining) in this process.",
    no_args_is_help=True,
    add_completion=False,
)

MAX_BATCHES = 8  # rollout batches one command rolls out before it stops asking for failures (the workflow's too)

DataDir = Annotated[Path | None, typer.Option(help="episode store root (default DATA_DIR)")]
DatabaseUrl = Annotated[str | None, typer.Option(help="database (default DATABASE_URL)")]
Synthetic = Annotated[
    bool,
    typer.Option(
        "--synthetic/--no-synthetic",
        help="the synthetic operator reviews and corrects; without it the command stops at the review queue",
    ),
]
Rounds = Annotated[int, typer.Option(help="rounds to run to the end (each: collect, retrain, open the next)")]
MaxBatches = Annotated[int, typer.Option(help="rollout batches this command rolls out at most")]


def _fail(message: str) -> NoReturn:
    typer.echo(f"error: {' '.join(str(message).split())}", err=True)
    raise typer.Exit(code=1)


def _note(line: str) -> None:
    typer.echo(line, err=True)


def _message(error: BaseException) -> str:
    text = str(error.args[0]) if isinstance(error, KeyError) and error.args else str(error)
    return " ".join(text.split()) or type(error).__name__


# ---- where the data is -----------------------------------------------------------------------------------
def _open_place(data_dir: Path | None, database_url: str | None) -> DataPlace:
    """The data place, its database migrated and the simulator's catalog (tasks) in it."""
    from vrdagger.data.migrate import upgrade
    from vrdagger.policy.jobs.place import DataPlace
    from vrdagger.sim.catalog import sync_catalog

    place = DataPlace.resolve(data_dir, database_url)
    try:
        place.data_dir.mkdir(parents=True, exist_ok=True)
        upgrade(place.database_url)
        with place.open_database() as database:
            sync_catalog(database)
    except Exception as error:  # noqa: BLE001 - one line for the operator, not a traceback
        _fail(f"cannot open the data place ({place.data_dir}, {place.database_url}): {_message(error)}")
    return place


def _checkpoint_in_place(place: DataPlace, given: Path, task: str) -> str:
    """`given` as a path under DATA_DIR (what a round stores): a file under it is named as it is, one elsewhere
    is copied in (`runs/imported/<content hash>/policy.pt`, so the same file is the same checkpoint again).
    Refused unless it is a readable policy checkpoint (trained on `task`, where it says)."""
    import hashlib
    import shutil

    from vrdagger.policy.checkpoint import CheckpointError, load_checkpoint

    data_dir = place.data_dir.resolve()
    candidates = [given] if given.is_absolute() else [data_dir / given, Path.cwd() / given]
    found = next((path.resolve() for path in candidates if path.is_file()), None)
    if found is None:
        _fail(f"no checkpoint {str(given)!r} (looked under the data directory {data_dir} and here)")
    try:
        trained_on = load_checkpoint(found).get("meta", {}).get("task")
    except CheckpointError as error:
        _fail(_message(error))
    if trained_on not in (None, task):
        _fail(f"checkpoint {found} was trained on task {trained_on!r}, not {task!r}")
    if data_dir in found.parents:
        return found.relative_to(data_dir).as_posix()
    digest = hashlib.sha256(found.read_bytes()).hexdigest()[:16]
    relative = Path("runs") / "imported" / digest / "policy.pt"
    target = data_dir / relative
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name("policy.pt.tmp")
        shutil.copyfile(found, tmp)
        os.replace(tmp, target)
        _note(f"copied {found} to {target}")
    return relative.as_posix()


# ---- a round as the command sees it ------------------------------------------------------------------------
@dataclass(frozen=True)
class _Round:
    id: str
    task: str
    index: int
    method: str
    status: str
    seed: int
    settings: LoopSettings
    checkpoint: str

    @property
    def name(self) -> str:
        return f"round {self.index} ({self.task}, {self.method})"


def _round(place: DataPlace, round_id: str) -> _Round:
    from vrdagger.active.round_engine import settings_of
    from vrdagger.active.round_store import get_round

    with place.open_database() as database, database.session() as db:
        row = get_round(db, round_id)
        return _Round(
            row.id, row.task_id, row.index, row.method, row.status, row.seed, settings_of(row), row.config["checkpoint"]
        )


@dataclass
class _Progress:
    """Where a round's collection is: the batch it rolls out, and (once rolled out) the queue it offered."""

    batch: int
    queue: list[str] | None = None


def _progress_path(place: DataPlace, round_id: str) -> Path:
    return place.data_dir / "loop" / f"{round_id}.json"


def _save_progress(place: DataPlace, round_id: str, progress: _Progress) -> None:
    path = _progress_path(place, round_id)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"batch": progress.batch, "queue": progress.queue}))
    os.replace(tmp, path)


def _load_progress(place: DataPlace, view: _Round) -> _Progress:
    """The saved progress; without it, the last batch that has a stored rollout (the queue still to ask for)."""
    from sqlalchemy import func, select

    from vrdagger.data.models import Episode

    path = _progress_path(place, view.id)
    if path.is_file():
        raw = json.loads(path.read_text())
        return _Progress(int(raw["batch"]), raw["queue"])
    with place.open_database() as database, database.session() as db:
        last_seed = db.scalar(
            select(func.max(Episode.seed)).where(Episode.round_id == view.id, Episode.kind == "rollout")
        )
    return _Progress(0 if last_seed is None else (last_seed - view.seed) // view.settings.rollouts_per_batch)


@dataclass
class _Counts:
    rollouts: int = 0
    failed: int = 0
    reviewed: int = 0
    corrections: int = 0
    operator_s: float = 0.0
    used: dict[str, str] = field(default_factory=dict)  # budget -> "used/limit"
    spent: tuple[str, ...] = ()


def _counts(db, round_id: str) -> _Counts:
    from sqlalchemy import func, select

    from vrdagger.active.round_store import budgets_of, get_round, usage_of
    from vrdagger.active.rounds import spent_budgets
    from vrdagger.data.models import Episode, ReviewDecision

    def count(*where) -> int:
        return int(db.execute(select(func.count(Episode.id)).where(Episode.round_id == round_id, *where)).scalar_one())

    row = get_round(db, round_id)
    budgets, usage = budgets_of(db, row), usage_of(db, round_id)
    reviewed = db.execute(select(func.count(ReviewDecision.id)).where(ReviewDecision.round_id == round_id)).scalar_one()
    seconds = "-" if budgets.operator_time_s is None else f"{budgets.operator_time_s:g}"
    return _Counts(
        rollouts=count(Episode.kind == "rollout"),
        failed=count(Episode.kind == "rollout", Episode.success.is_(False)),
        reviewed=int(reviewed),
        corrections=usage.corrections,
        operator_s=usage.operator_s,
        used={
            "corrections": f"{usage.corrections}/{budgets.corrections_per_round}",
            "samples": f"{usage.samples}/{budgets.retrain_after_samples}",
            "operator_s": f"{usage.operator_s:.1f}/{seconds}",
        },
        spent=spent_budgets(budgets, usage),
    )


def _round_counts(place: DataPlace, round_id: str) -> _Counts:
    with place.open_database() as database, database.session() as db:
        return _counts(db, round_id)


# ---- the stages ---------------------------------------------------------------------------------------------
def _bar(total: int, desc: str, unit: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, dynamic_ncols=True)


def _stored(place: DataPlace, round_id: str, seeds: list[int]) -> bool:
    """Every seed of the unit has its finalised rollout (a rerun of the unit would write nothing)."""
    from sqlalchemy import func, select

    from vrdagger.active.rollouts import rollout_episode_id
    from vrdagger.data.models import Episode

    ids = [rollout_episode_id(round_id, seed) for seed in seeds]
    with place.open_database() as database, database.session() as db:
        done = db.execute(
            select(func.count(Episode.id)).where(Episode.id.in_(ids), Episode.status == "finalised")
        ).scalar_one()
    return done == len(ids)


def _roll_out(place: DataPlace, view: _Round, batch: int) -> None:
    from vrdagger.active import round_engine

    units = round_engine.rollout_batches(place, view.id, batch)
    with _bar(sum(len(u) for u in units), f"round {view.index} rollouts (batch {batch})", "rollout") as bar:
        for seeds in units:
            if not _stored(place, view.id, seeds):
                round_engine.roll_out(place, view.id, seeds)
            bar.update(len(seeds))


def _prepared(place: DataPlace, view: _Round, episode_id: str) -> bool:
    """What `prepare_review` writes is all there: the trace and every snippet's media (HIL: the whole rollout's)."""
    from vrdagger.active.review_store import snippets_of

    media = place.store.media_root / episode_id
    if view.method == "hil":
        return (media / "rollout.mp4").is_file() and (media / "rollout.poses.json").is_file()
    if not trace_path(place.data_dir, episode_id).is_file():
        return False
    with place.open_database() as database, database.session() as db:
        snippets = snippets_of(db, episode_id)
        return bool(snippets) and all(
            s.media_path
            and (place.data_dir / s.media_path).is_file()
            and (media / f"snippet-{s.rank}.poses.json").is_file()
            for s in snippets
        )


def _prepare(place: DataPlace, view: _Round, queue: list[str]) -> None:
    from vrdagger.active import round_engine

    what = "media" if view.method == "hil" else "scoring + media"
    with _bar(len(queue), f"round {view.index} {what}", "rollout") as bar:
        for episode_id in queue:
            if not _prepared(place, view, episode_id):
                round_engine.prepare_review(place, view.id, episode_id)
            bar.update(1)


def _operate(place: DataPlace, view: _Round, queue: list[str]) -> OperateReport:
    """The synthetic operator works the queue one rollout at a time (what one `operate` over the whole queue
    does, with a bar): it skips decided rollouts and stops when a budget is spent."""
    from vrdagger.active.synthetic_round import OperateReport, operate

    total = OperateReport()
    with _bar(len(queue), f"round {view.index} reviews + corrections", "rollout") as bar:
        for episode_id in queue:
            report = operate(place, view.id, [episode_id])
            total.reviewed += report.reviewed
            total.corrections += report.corrections
            total.rejected += report.rejected
            total.spent = report.spent
            bar.set_postfix(picked=len(total.corrections), rejected=len(total.rejected), refresh=False)
            bar.update(1)
            if report.spent:
                break
    return total


def _waiting(place: DataPlace, round_id: str, queue: list[str]) -> int:
    """Rollouts of the queue people still have to decide on (or take over from, after a pick)."""
    from sqlalchemy import select

    from vrdagger.data.models import ReviewDecision

    with place.open_database() as database, database.session() as db:
        decisions = {
            d.episode_id: d
            for d in db.scalars(
                select(ReviewDecision).where(ReviewDecision.round_id == round_id, ReviewDecision.episode_id.in_(queue))
            )
        }
    return sum(
        1
        for e in queue
        if e not in decisions or (decisions[e].decision == "picked" and not decisions[e].correction_episode_id)
    )


def _retrain(place: DataPlace, view: _Round) -> tuple[str, str]:
    """Retrain after the round (found again when it was done) and open the next round: (checkpoint, next id)."""
    from vrdagger.active import retraining

    _note(f"{view.name}: retraining on the base demonstrations and the corrections so far")
    checkpoint, _ = retraining.retrain(place, view.id, progress_bar=True)
    return checkpoint, retraining.next_round(place, view.id, checkpoint)


def _collect(place: DataPlace, view: _Round, synthetic: bool, max_batches: int) -> str:
    """Collect until a budget is spent ("spent"), or people have to review ("waiting"), or `max_batches` batches
    spent nothing ("stopped"), or the method collects nothing here ("bc")."""
    from vrdagger.active import round_engine

    progress = _load_progress(place, view)
    rolled_out = 0
    while True:
        if round_engine.refresh(place, view.id) or _round(place, view.id).status != "open":
            return "spent"
        if view.method == "bc":
            return "bc"
        if progress.queue is None:
            if rolled_out >= max_batches:
                return "stopped"
            _roll_out(place, view, progress.batch)
            rolled_out += 1
            progress.queue = round_engine.to_review(place, view.id)
            _save_progress(place, view.id, progress)
        queue = progress.queue
        _prepare(place, view, queue)
        if synthetic:
            if _operate(place, view, queue).spent:
                return "spent"
        elif _waiting(place, view.id, queue):
            return "waiting"
        progress = _Progress(progress.batch + 1)
        _save_progress(place, view.id, progress)


def _summary(view: _Round, counts: _Counts, checkpoint: str, following: _Round) -> str:
    return (
        f"{view.name}: {counts.rollouts} rollouts, {counts.failed} failed, {counts.reviewed} reviewed, "
        f"{counts.corrections} corrections, operator {counts.operator_s:.1f} s; spent "
        f"{', '.join(counts.spent) or 'nothing'}; new checkpoint {checkpoint}; round {following.index} open "
        f"({following.id})"
    )


def _stopped(view: _Round, outcome: str, counts: _Counts, max_batches: int) -> str:
    resume = f"`vrdagger loop resume --task {view.task}`"
    if outcome == "waiting":
        return (
            f"{view.name}: {counts.rollouts} rollouts, {counts.failed} failed; the review queue is ready "
            f"({counts.reviewed} reviewed so far): people review it through the API, then {resume} goes on "
            f"(add --synthetic for the synthetic operator)"
        )
    if outcome == "bc":
        return (
            f"{view.name}: behaviour cloning rolls out and reviews nothing; its samples are new demonstrations "
            f"recorded through the API (the synthetic operator records none); {resume} retrains once a budget is spent"
        )
    return (
        f"{view.name}: no budget spent after {max_batches} rollout batches ({counts.rollouts} rollouts, "
        f"{counts.failed} failed, {counts.corrections} corrections); {resume} rolls out more"
    )


def _drive(place: DataPlace, round_id: str, rounds: int, synthetic: bool, max_batches: int) -> None:
    """Run `rounds` rounds from `round_id` (open, training, or closed without its next round yet)."""
    for _ in range(rounds):
        view = _round(place, round_id)
        stage = "collection"
        try:
            if view.status == "open":
                _note(f"{view.name} ({view.id}): collecting with {view.checkpoint}")
                outcome = _collect(place, view, synthetic, max_batches)
                if outcome != "spent":
                    typer.echo(_stopped(view, outcome, _round_counts(place, view.id), max_batches))
                    return
            stage = "retraining"
            checkpoint, following = _retrain(place, view)
        except typer.Exit:
            raise
        except KeyboardInterrupt:
            typer.echo(
                f"interrupted in {view.name}'s {stage}: `vrdagger loop resume --task {view.task}` continues", err=True
            )
            raise typer.Exit(code=130) from None
        except Exception as error:  # noqa: BLE001 - one line (the stage and why), then resume
            _fail(
                f"{view.name} failed in its {stage}: {type(error).__name__}: {_message(error)} "
                f"(`vrdagger loop resume --task {view.task}` continues from there)"
            )
        typer.echo(_summary(view, _round_counts(place, view.id), checkpoint, _round(place, following)))
        round_id = following


def _positive(name: str, value: int) -> None:
    if value < 1:
        _fail(f"{name} must be a positive integer, got {value}")


# ---- the commands -------------------------------------------------------------------------------------------
@loop_app.command("run")
def run(
    checkpoint: Annotated[
        Path, typer.Option(help="the first policy: a path under DATA_DIR (runs/x/policy.pt), or a file copied there")
    ],
    task: Annotated[str, typer.Option(help="valve | drawer | pan")] = "valve",
    method: Annotated[str, typer.Option(help="corrective | hil | bc")] = "corrective",
    rounds: Rounds = 1,
    corrections_per_round: Annotated[int, typer.Option(help="takeovers a round pays for")] = 50,
    reviews_per_batch: Annotated[int, typer.Option(help="failed rollouts offered per batch of rollouts")] = 25,
    retrain_after: Annotated[int, typer.Option(help="kept samples that close the round")] = 50,
    operator_time: Annotated[float | None, typer.Option(help="operator seconds that close the round")] = None,
    rollouts_per_batch: Annotated[int, typer.Option(help="Default rollouts of the policy per batch")] = 64,
    batch_size: Annotated[int, typer.Option(help="rollouts per retry unit (one batched simulation)")] = 16,
    num_envs: Annotated[int, typer.Option(help="simulations stepped together")] = 16,
    nthread: Annotated[int, typer.Option(help="simulation threads (0: all cores)")] = 0,
    n_passes: Annotated[int, typer.Option(help="MC-dropout passes N")] = 10,
    preset: Annotated[str, typer.Option(help="retraining's preset: cpu-small | paper | tiny ...")] = "cpu-small",
    train_epochs: Annotated[int | None, typer.Option(help="override the preset's epochs in retraining")] = None,
    demos: Annotated[
        int, typer.Option(help="scripted demonstrations the first policy saw; retraining keeps them")
    ] = 50,
    seed: Annotated[int, typer.Option(help="the first round's first rollout seed")] = 0,
    synthetic: Synthetic = False,
    max_batches: MaxBatches = MAX_BATCHES,
    data_dir: DataDir = None,
    database_url: DatabaseUrl = None,
) -> None:
    """Open the task's round with CHECKPOINT and run it (and the rounds after it) in this process."""
    from vrdagger.policy.configuration_diffusion import ConfigError
    from vrdagger.policy.jobs.inputs import config_from
    from vrdagger.sim.tasks import TASKS

    if task not in TASKS:
        _fail(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    if method not in METHODS:
        _fail(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    _positive("--rounds", rounds)
    _positive("--max-batches", max_batches)
    train: dict[str, Any] = {"preset": preset, **({"epochs": train_epochs} if train_epochs is not None else {})}
    try:
        budgets = RoundBudgets(
            corrections_per_round=corrections_per_round,
            reviews_per_batch=reviews_per_batch,
            retrain_after_samples=retrain_after,
            operator_time_s=operator_time,
        )
        settings = LoopSettings(
            method=method,
            rollouts_per_batch=rollouts_per_batch,
            batch_size=batch_size,
            num_envs=num_envs,
            nthread=nthread,
            n_passes=n_passes,
            train=train,
            demos=demos,
        )
        config_from(train)
        if demos < 1 or nthread < 0:
            raise ValueError(f"--demos must be positive and --nthread non-negative, got {demos} and {nthread}")
    except (ConfigError, ValueError, KeyError) as error:
        _fail(_message(error))
    place = _open_place(data_dir, database_url)
    relative = _checkpoint_in_place(place, checkpoint, task)
    from vrdagger.active.round_engine import start_round

    try:
        round_id = start_round(place, task, relative, budgets, settings, seed=seed)
    except (ActiveError, ValueError) as error:
        _fail(f"{_message(error)} (`vrdagger loop resume --task {task}` continues the open round)")
    taken_up = _round(place, round_id)
    if taken_up.seed != seed:
        _fail(
            f"task {task!r} has open {taken_up.name.split(' (')[0]} ({round_id}) rolling out from seed "
            f"{taken_up.seed}, not {seed} (`vrdagger loop resume --task {task}` continues it)"
        )
    _drive(place, round_id, rounds, synthetic, max_batches)


def _resumable(place: DataPlace, task: str | None) -> str:
    """The round to resume: the task's open or training round; or its last round when that one is closed and
    the next round was never opened (stopped between retraining and opening it)."""
    from sqlalchemy import select

    from vrdagger.data.models import Round

    with place.open_database() as database, database.session() as db:
        query = select(Round).order_by(Round.task_id, Round.index)
        rows = list(db.scalars(query.where(Round.task_id == task) if task else query))
        if not rows:
            _fail(f"no round of task {task!r} to resume" if task else "no round to resume")
        last: dict[str, Round] = {}
        for row in rows:
            last[row.task_id] = row  # ordered by index: the task's last round wins
        going = [row for row in rows if row.status in ("open", "training")]
        candidates = going or [row for row in last.values() if row.status == "closed"]
        tasks = sorted({row.task_id for row in candidates})
        if not going and not all((place.runs_dir / f"round-{row.id}" / "policy.pt").is_file() for row in candidates):
            _fail(f"no open round {f'of task {task!r} ' if task else ''}to resume")
        if len(tasks) > 1:
            _fail(f"rounds of several tasks can be resumed ({', '.join(tasks)}): name one with --task")
        return max(candidates, key=lambda row: row.index).id


@loop_app.command("resume")
def resume(
    task: Annotated[
        str | None, typer.Option(help="the task whose round to resume (needed when several are open)")
    ] = None,
    rounds: Rounds = 1,
    synthetic: Synthetic = False,
    max_batches: MaxBatches = MAX_BATCHES,
    data_dir: DataDir = None,
    database_url: DatabaseUrl = None,
) -> None:
    """Continue the task's open (or training) round from where it stopped, with the settings stored on it."""
    _positive("--rounds", rounds)
    _positive("--max-batches", max_batches)
    place = _open_place(data_dir, database_url)
    round_id = _resumable(place, task)
    view = _round(place, round_id)
    _note(f"resuming {view.name} ({view.id}, {view.status})")
    _drive(place, round_id, rounds, synthetic, max_batches)


@loop_app.command("status")
def status(
    task: Annotated[str | None, typer.Option(help="only this task's rounds")] = None,
    data_dir: DataDir = None,
    database_url: DatabaseUrl = None,
) -> None:
    """The rounds: index, method, status, budgets used/limit and counts."""
    from sqlalchemy import select

    from vrdagger.data.models import Round

    place = _open_place(data_dir, database_url)
    header = (
        "task",
        "round",
        "method",
        "status",
        "corrections",
        "samples",
        "operator s",
        "rollouts",
        "failed",
        "reviewed",
        "checkpoint",
    )
    lines: list[tuple[str, ...]] = [header]
    with place.open_database() as database, database.session() as db:
        query = select(Round).order_by(Round.task_id, Round.index)
        for row in db.scalars(query.where(Round.task_id == task) if task else query):
            c = _counts(db, row.id)
            lines.append(
                (
                    row.task_id,
                    str(row.index),
                    row.method,
                    row.status,
                    c.used["corrections"],
                    c.used["samples"],
                    c.used["operator_s"],
                    str(c.rollouts),
                    str(c.failed),
                    str(c.reviewed),
                    str((row.config or {}).get("checkpoint", "-")),
                )
            )
    if len(lines) == 1:
        typer.echo(f"no rounds{f' of task {task!r}' if task else ''}")
        return
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    for line in lines:
        typer.echo("  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip())
