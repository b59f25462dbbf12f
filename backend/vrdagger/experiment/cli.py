"""`vrdagger experiment run | status | report`: Table I, the collection times and the signal check, by preset.

    vrdagger experiment run --preset tiny                     # the whole pipeline in minutes
    vrdagger experiment run --preset quick --report-to docs/results/quick   # hours on 2 cores; resumable
    vrdagger experiment run --preset paper --dry-run          # every job it would run
    vrdagger experiment lanes --preset quick --report-to docs/results/quick   # what is left, runs side by side
    vrdagger experiment status --preset quick                 # where a run stands
    vrdagger experiment report --preset quick --out docs/results/quick
    vrdagger experiment report --published docs/results/quick   # every cell published there, from any run

A run lives in its directory (default var/experiment/<preset>): run it again and it continues where it
stopped. Bad input exits with code 1 and one line on stderr; Ctrl-C exits with 130 and says how to continue.
"""

from __future__ import annotations

import os
import shlex
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer

experiment_app = typer.Typer(
    help="The experiment: Table I, collection time per method, the uncertainty-signal check.",
    no_args_is_help=True,
    add_completion=False,
)

Preset = Annotated[str, typer.Option(help="paper | quick | tiny")]
RunDirOption = Annotated[
    Path | None, typer.Option("--run-dir", help="the run's directory (default var/experiment/<preset>)")
]


def _fail(message: str) -> NoReturn:
    typer.echo(f"error: {' '.join(str(message).split())}", err=True)
    raise typer.Exit(code=1)


def _preset(name: str):
    from vrdagger.experiment.presets import preset_named

    try:
        return preset_named(name)
    except ValueError as error:
        _fail(str(error))


def _run_dir(preset: str, given: Path | None):
    from vrdagger.experiment.run_state import RunDir
    from vrdagger.settings import REPO_ROOT

    return RunDir((given or REPO_ROOT / "var" / "experiment" / preset).resolve())


def _subset(raw: str | None, allowed: tuple, kind: str, cast: Callable[[str], Any] = str) -> tuple | None:
    if raw is None:
        return None
    try:
        values = tuple(cast(v.strip()) for v in raw.split(",") if v.strip())
    except ValueError:
        _fail(f"--{kind} must be a comma-separated list, got {raw!r}")
    unknown = [v for v in values if v not in allowed]
    if unknown or not values:
        _fail(f"--{kind} {raw!r}: not in this preset ({', '.join(map(str, allowed))})")
    return values


def _matching(jobs: list, raw: str) -> list:
    """The jobs whose key matches one of the comma-separated shell-style patterns, in plan order."""
    from fnmatch import fnmatchcase

    patterns = [p.strip() for p in raw.split(",") if p.strip()]
    chosen = [j for j in jobs if any(fnmatchcase(j.key, p) for p in patterns)]
    if not chosen:
        _fail(f"--only {raw!r} matches no job of this plan (keys look like train/valve/bc150/s0)")
    return chosen


@experiment_app.command("run")
def run(
    preset: Preset = "tiny",
    run_dir: RunDirOption = None,
    tasks: Annotated[str | None, typer.Option(help="only these tasks of the preset (comma-separated)")] = None,
    seeds: Annotated[str | None, typer.Option(help="only these seeds of the preset (comma-separated)")] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="list every job and exit")] = False,
    only: Annotated[
        str | None,
        typer.Option(
            help="only the jobs whose key matches one of these patterns (comma-separated, shell-style: "
            "'train/*/bc150/*'); what they need must be done or published"
        ),
    ] = None,
    max_jobs: Annotated[int | None, typer.Option(help="stop after running this many jobs")] = None,
    report_to: Annotated[
        Path | None,
        typer.Option(
            help="rewrite the report there after every job, publish finished cells' results there, and continue "
            "from the results published there (a run outlives its machine: `published_work`)"
        ),
    ] = None,
) -> None:
    """Run (or continue) the preset's experiment."""
    from vrdagger.experiment.plan import build_plan, format_plan

    chosen = _preset(preset)
    jobs = build_plan(chosen, _subset(tasks, chosen.tasks, "tasks"), _subset(seeds, chosen.seeds, "seeds", int))
    if only is not None:
        jobs = _matching(jobs, only)
    if dry_run:
        typer.echo(format_plan(chosen, jobs), nl=False)
        return
    if max_jobs is not None and max_jobs < 1:
        _fail(f"--max-jobs must be positive, got {max_jobs}")
    from tqdm import tqdm

    from vrdagger.experiment.published_work import publish, seed_run
    from vrdagger.experiment.run_state import RunMismatch
    from vrdagger.experiment.runner import Runner

    run_state = _run_dir(preset, run_dir)
    if report_to is not None and (seeded := seed_run(run_state, report_to)):
        typer.echo(f"continuing from {seeded} published job results in {report_to}", err=True)
    try:
        run_state.begin(chosen)
    except RunMismatch as error:
        _fail(f"{error}; use another --run-dir")
    command = shlex.join(
        ["vrdagger", "experiment", "report", "--run-dir", str(run_state.root), "--out", str(report_to)]
    )
    bar = tqdm(total=len(jobs), desc=f"experiment {preset}", unit="job", dynamic_ncols=True)

    def progress(job, ran: bool) -> None:
        bar.update(1)
        bar.set_postfix_str(job.key, refresh=True)
        if ran and report_to is not None:
            from vrdagger.experiment.report import write_report

            publish(run_state, chosen, jobs, report_to)  # before the report: it reads the published figures
            seed_run(run_state, report_to)  # and the cells that runs beside this one published meanwhile
            write_report(run_state, report_to, command)

    runner = Runner(chosen, run_state, lambda line: tqdm.write(line, file=sys.stderr))
    # SIGTERM (`kill`, a service manager) stops the run as Ctrl-C does, its worker with it: a shell starts a
    # background job with SIGINT ignored, so TERM is how a run left in the background is stopped
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        ran = runner.execute(jobs, max_jobs, progress)
    except KeyboardInterrupt:
        typer.echo(
            f"interrupted: `vrdagger experiment run --preset {preset} --run-dir {run_state.root}` continues", err=True
        )
        raise typer.Exit(code=130) from None
    except Exception as error:  # noqa: BLE001 - one line: the job and why; rerunning continues there
        where = runner.job.key if runner.job else "start"
        _fail(f"{where} failed: {type(error).__name__}: {error} (run the same command again to continue)")
    finally:
        bar.close()
    left = sum(run_state.result(j.key) is None for j in jobs)
    typer.echo(
        f"experiment {preset}: ran {ran} jobs; {len(jobs) - left} of {len(jobs)} done; run directory {run_state.root}"
    )


@experiment_app.command("lanes")
def lanes(
    report_to: Annotated[Path, typer.Option(help="the results directory every run publishes into and continues from")],
    preset: Preset = "tiny",
    lanes: Annotated[int, typer.Option(help="runs side by side (each takes about one core)")] = os.cpu_count() or 1,
    tasks: Annotated[str | None, typer.Option(help="only these tasks of the preset (comma-separated)")] = None,
    seeds: Annotated[str | None, typer.Option(help="only these seeds of the preset (comma-separated)")] = None,
    run_root: Annotated[
        Path | None, typer.Option(help="where the runs' directories and logs go (default var/experiment)")
    ] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="list the streams and their jobs, and exit")] = False,
) -> None:
    """Run what is left of the preset's experiment as streams side by side (`experiment/lanes.py`), each a `run`
    in its own directory publishing into --report-to; run it again and it goes on from what is published."""
    from vrdagger.experiment.lanes import run_lanes, streams_left
    from vrdagger.experiment.plan import build_plan
    from vrdagger.experiment.published_work import published_units
    from vrdagger.settings import REPO_ROOT

    chosen = _preset(preset)
    if lanes < 1:
        _fail(f"--lanes must be positive, got {lanes}")
    jobs = build_plan(chosen, _subset(tasks, chosen.tasks, "tasks"), _subset(seeds, chosen.seeds, "seeds", int))
    streams = streams_left(chosen, jobs, published_units(report_to))
    root = (run_root or REPO_ROOT / "var" / "experiment").resolve()
    if dry_run:
        for stream in streams:
            typer.echo(f"{stream.name:<22} vrdagger {shlex.join(stream.command(preset, root, report_to)[3:])}")
        typer.echo(f"{len(streams)} streams left on {lanes} lanes")
        return
    from tqdm import tqdm

    signal.signal(signal.SIGTERM, signal.default_int_handler)  # as `run`: TERM stops a background run
    bar = tqdm(total=len(streams), desc=f"experiment {preset} lanes", unit="stream", dynamic_ncols=True)
    try:
        failed = run_lanes(
            streams,
            lanes,
            preset,
            root,
            report_to,
            lambda line: tqdm.write(line, file=sys.stderr),
            lambda _: bar.update(),
        )
    except KeyboardInterrupt:
        typer.echo(f"interrupted: the same command continues from what is published in {report_to}", err=True)
        raise typer.Exit(code=130) from None
    finally:
        bar.close()
    if failed:
        _fail(
            f"{len(failed)} of {len(streams)} streams failed ({', '.join(s.name for s in failed)}); their logs "
            f"are in {root / 'lanes'}; the same command runs them again"
        )
    typer.echo(f"experiment {preset}: {len(streams)} streams done; published in {report_to}")


@experiment_app.command("status")
def status(preset: Preset = "tiny", run_dir: RunDirOption = None) -> None:
    """Where the run stands: jobs done and left, the job it is in now and its last note."""
    import os

    from vrdagger.experiment.plan import build_plan
    from vrdagger.experiment.results import preset_of

    run_state = _run_dir(preset, run_dir)
    try:
        config = run_state.config()
    except FileNotFoundError as error:
        _fail(str(error))
    chosen = preset_of(run_state)
    jobs = build_plan(chosen)
    done = [j for j in jobs if run_state.result(j.key) is not None]
    typer.echo(
        f"run {run_state.root}: preset {chosen.name}, started {config['started']}, code {config['code'].get('commit')}"
    )
    typer.echo(f"jobs: {len(done)} of {len(jobs)} done")
    current = run_state.current()
    if current:
        alive = Path(f"/proc/{current.get('pid')}").exists() and current.get("pid") != os.getpid()
        state = "running" if alive and current.get("job") else "not running"
        typer.echo(f"now: {state}; last note at {current['at']}: {current.get('job') or '-'}: {current['note']}")
        for line in _training_progress(run_state):
            typer.echo(f"      {line}")
    for job in jobs:
        typer.echo(f"  {'done' if job in done else '    '}  {job.key}")


def _training_progress(run_state) -> list[str]:
    """The trainings under way in any of the run's places (their TrainingRun rows): run directory and progress
    (BC trains in its cell's demonstrations place, a chain retrains in its own)."""
    from sqlalchemy import select

    from vrdagger.data.models import TrainingRun

    lines = []
    for database_path in sorted((run_state.root / "places").glob("*/vrdagger.db")):
        with run_state.place(database_path.parent.name).open_database() as database, database.session() as db:
            running = db.scalars(select(TrainingRun).where(TrainingRun.status == "running"))
            lines += [
                f"training {Path((r.config or {}).get('run_dir', '?')).name}: {100 * (r.progress or 0):.0f} %"
                for r in running
            ]
    return lines


@experiment_app.command("report")
def report(
    preset: Preset = "tiny",
    run_dir: RunDirOption = None,
    out: Annotated[Path | None, typer.Option(help="where the report goes (default docs/results/<preset>)")] = None,
    published: Annotated[
        Path | None,
        typer.Option(
            help="report what is published there (every run that published there, runs of other cells side by "
            "side included) instead of one run directory; --out defaults to it"
        ),
    ] = None,
) -> None:
    """Write the run's tables, plots and results.json (from the run's own files)."""
    import tempfile

    from vrdagger.experiment.published_work import seed_run
    from vrdagger.experiment.report import write_report
    from vrdagger.experiment.run_state import RunDir
    from vrdagger.settings import REPO_ROOT

    with tempfile.TemporaryDirectory(prefix="vrdagger-report-") as scratch:
        if published is not None:
            if run_dir is not None:
                _fail("--published and --run-dir name two sources: give one")
            run_state, target = RunDir(Path(scratch)), out or published
            seed_run(run_state, published, to_continue=False)
            source = ["--published", str(published)]
        else:
            run_state = _run_dir(preset, run_dir)
            target = out or REPO_ROOT / "docs" / "results" / preset
            source = ["--run-dir", str(run_state.root)]
        if not run_state.config_path.is_file():
            _fail(f"no experiment run in {published or run_state.root} (no run.json)")
        command = shlex.join(["vrdagger", "experiment", "report", *source, "--out", str(target)])
        results = write_report(run_state, target, command, published)
    typer.echo(f"report of {results['jobs']['done']} of {results['jobs']['planned']} jobs in {target}")
