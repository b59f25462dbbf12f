"""`vrdagger hand ...`: embodiment tools (mounted by the main CLI as `hand_app`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import typer

if TYPE_CHECKING:  # the commands load MuJoCo when run, so that `vrdagger` starts without it
    from vrdagger.sim.embodiment import EmbodimentSpec

# `sim` does not import `retarget` (DESIGN: dependencies point one way). The main CLI, which may import both,
# registers here a function that retargets the standard motion for a spec and returns a one-line summary,
# e.g. "mean keypoint error 4.1 mm, p95 7.9 mm over 240 frames".
RETARGET_REPORTERS: list[Callable[[EmbodimentSpec], str]] = []

hand_app = typer.Typer(help="Robot hands and grippers: list and check embodiment specs.", no_args_is_help=True)


@hand_app.command("check")
def check(spec: str = typer.Argument(..., help="embodiment id (e.g. xhand_right) or path to its YAML spec")) -> None:
    """Load SPEC, check it against its MJCF (limits, sites, sensors, mapping, self-collision at rest)."""
    from vrdagger.sim.hand_check import check_embodiment

    report = check_embodiment(spec)
    if not report.ok:
        first = report.errors[0]
        prefix = "" if first.startswith(str(spec)) else f"{spec}: "
        more = f" (+{len(report.errors) - 1} more)" if len(report.errors) > 1 else ""
        typer.echo(f"error: {prefix}{first}{more}", err=True)
        raise typer.Exit(code=1)
    s = report.spec
    if s is None:  # a report without errors holds the spec it checked
        raise RuntimeError(f"{spec}: the check reported no error but holds no spec")
    typer.echo(f"{s.name}: ok")
    for note in report.notes:
        typer.echo(f"  {note}")
    typer.echo("  joints: " + ", ".join(f"{j.name} [{j.range[0]:g}, {j.range[1]:g}]" for j in s.joints))
    if not RETARGET_REPORTERS:
        typer.echo("  retargeting error on the standard motion: not available (no retargeter registered)")
    for reporter in RETARGET_REPORTERS:
        typer.echo(f"  retargeting error on the standard motion: {reporter(s)}")


@hand_app.command("list")
def list_hands() -> None:
    """List the embodiments shipped under assets/embodiments."""
    from vrdagger.sim.embodiment import available_embodiments

    for name in available_embodiments():
        typer.echo(name)
