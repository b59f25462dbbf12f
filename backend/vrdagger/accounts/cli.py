"""`vrdagger users add|list|role|disable|token`: accounts from the command line, on the configured database."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import NoReturn

import typer
from sqlalchemy.orm import Session

from vrdagger.accounts.passwords import WeakPassword
from vrdagger.accounts.users import AccountError, add_user, get_user, list_users, set_disabled, set_role

users_app = typer.Typer(help="Accounts: operators, managers, admins.", no_args_is_help=True)


def _fail(message: str) -> NoReturn:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code=1)


@contextlib.contextmanager
def _database() -> Iterator[Session]:
    """A session on the migrated database, committed at the end; a refusal is one line and exit code 1."""
    from vrdagger.data.database import Database
    from vrdagger.data.migrate import upgrade
    from vrdagger.settings import get_settings

    settings = get_settings()
    settings.ensure_dirs()
    upgrade(settings.resolved_database_url)
    database = Database(settings.resolved_database_url)
    try:
        with database.session() as db:
            yield db
    except (AccountError, WeakPassword) as refusal:
        _fail(str(refusal))
    finally:
        database.dispose()


@users_app.command("add")
def add(
    name: str = typer.Argument(..., help="the login name"),
    role: str = typer.Option("operator", help="operator | manager | admin"),
    password: str = typer.Option(
        ..., prompt=True, hide_input=True, confirmation_prompt=True, help="asked for when not given"
    ),
) -> None:
    """Add an account."""
    with _database() as db:
        user = add_user(db, name, password, role)
        typer.echo(f"added {user.name} ({user.role})")


@users_app.command("list")
def list_command() -> None:
    """Every account, its role and whether it is disabled."""
    with _database() as db:
        for user in list_users(db):
            state = "disabled" if user.disabled_at is not None else "active"
            typer.echo(f"{user.name}\t{user.role}\t{state}\t{user.created_at:%Y-%m-%d}")


@users_app.command("role")
def role(name: str, new_role: str = typer.Argument(..., metavar="ROLE", help="operator | manager | admin")) -> None:
    """Change an account's role."""
    with _database() as db:
        user = set_role(db, get_user(db, name), new_role)
        typer.echo(f"{user.name} is now {user.role}")


@users_app.command("disable")
def disable(name: str, enable: bool = typer.Option(False, "--enable", help="enable it again instead")) -> None:
    """Disable an account (it is signed out everywhere at once), or enable it again."""
    with _database() as db:
        user = set_disabled(db, get_user(db, name), not enable)
        typer.echo(f"{user.name} is {'enabled' if enable else 'disabled and signed out'}")


@users_app.command("token")
def token(name: str) -> None:
    """Print a bearer token of NAME for a script (VRDAGGER_TOKEN, `vrdagger client --token`); valid 30 days."""
    from vrdagger.accounts.credentials import issue
    from vrdagger.settings import get_settings

    with _database() as db:
        user = get_user(db, name)
        if user.disabled_at is not None:
            _fail(f"user {name!r} is disabled")
        typer.echo(issue(db, user, "bearer", get_settings().signing_key).secret)
