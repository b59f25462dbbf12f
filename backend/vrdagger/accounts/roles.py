"""The roles, in rising order: operators record and correct; managers also edit budgets, start rounds, export and
discard; admins also manage users."""

from __future__ import annotations

from typing import Literal

from vrdagger.data.models.vocabularies import ROLES

Role = Literal["operator", "manager", "admin"]


def allows(role: str, needed: str) -> bool:
    """True when `role` may do what `needed` may (a manager may do what an operator may)."""
    return role in ROLES and ROLES.index(role) >= ROLES.index(needed)
