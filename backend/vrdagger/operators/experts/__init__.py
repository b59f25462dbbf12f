"""Scripted experts per task: `make_expert(env)` or `make_expert(task, layout, ...)`."""

from __future__ import annotations

from vrdagger.operators.experts.base import Expert, ExpertStyle
from vrdagger.operators.experts.drawer import DrawerExpert
from vrdagger.operators.experts.pan import PanExpert
from vrdagger.operators.experts.valve import ValveExpert

EXPERTS: dict[str, type[Expert]] = {"valve": ValveExpert, "drawer": DrawerExpert, "pan": PanExpert}


def make_expert(env, style: ExpertStyle | None = None, seed: int = 0, taking_over: bool = False) -> Expert:
    """The scripted expert for `env`'s task and embodiment (`env`: a VRDaggerEnv or BatchedEnv); `taking_over`:
    it corrects from a restored mid-episode state, carrying on in the phase that state is in."""
    try:
        cls = EXPERTS[env.task.name]
    except KeyError:
        raise ValueError(f"no scripted expert for task {env.task.name!r}") from None
    return cls(
        env.task,
        env.layout,
        env.control_dt,
        style=style,
        seed=seed,
        embodiment=env.embodiment.name,
        taking_over=taking_over,
    )


__all__ = ["EXPERTS", "Expert", "ExpertStyle", "make_expert"]
