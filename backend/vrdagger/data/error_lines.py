"""An exception as the one line a command prints for it: a database that cannot be reached says so in one line,
not in psycopg's three and SQLAlchemy's pointer to its docs."""

from __future__ import annotations

from sqlalchemy.exc import DBAPIError


def one_line(error: BaseException) -> str:
    cause = error.orig if isinstance(error, DBAPIError) and error.orig is not None else error
    text = str(cause.args[0]) if isinstance(cause, KeyError) and cause.args else str(cause)
    return " ".join(text.split()) or type(cause).__name__
