"""The base of the response models that are read off a database row."""

from __future__ import annotations

from typing import Any, Self

from pydantic import BaseModel


class RowOut(BaseModel):
    """A response model whose fields are, by default, the row's attributes of the same names."""

    @classmethod
    def of_row(cls, row: object, **given: Any) -> Self:
        """The model of `row`: each field the row's attribute of its name, but those `given` (computed or renamed)."""
        return cls(**{name: getattr(row, name) for name in cls.model_fields if name not in given}, **given)
