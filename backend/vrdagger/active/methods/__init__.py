"""Data-collection methods as strategies (base.py says what a method decides)."""

from __future__ import annotations

from vrdagger.active.methods.base import FailedRollout, Method
from vrdagger.active.methods.bc import BCMethod
from vrdagger.active.methods.corrective import CorrectiveMethod
from vrdagger.active.methods.hil import HILMethod

METHODS: dict[str, type[Method]] = {cls.name: cls for cls in (CorrectiveMethod, HILMethod, BCMethod)}


def method_named(name: str, **options) -> Method:
    """The method called `name` ('corrective', 'hil', 'bc'), built with `options`."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; known: {sorted(METHODS)}")
    return METHODS[name](**options)


__all__ = ["METHODS", "BCMethod", "CorrectiveMethod", "FailedRollout", "HILMethod", "Method", "method_named"]
