"""Find or start the real Redis and PostgreSQL servers that tests talk to, on loopback only.

A reachable server on the standard port is used as it is; otherwise the Debian server binary is started on a
free port under a temporary directory and stopped afterwards. Nothing is mocked.
"""

from __future__ import annotations

import contextlib
import glob
import os
import shutil
import socket
import subprocess
import tempfile
import time
import uuid
from collections.abc import Iterator
from pathlib import Path


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def port_open(port: int, host: str = "127.0.0.1") -> bool:
    with socket.socket() as sock:
        sock.settimeout(0.5)
        return sock.connect_ex((host, port)) == 0


def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise RuntimeError(f"{what} did not come up within {timeout:.0f} s")


# On a server that is already running, tests keep to a database of their own; VRDAGGER_TEST_REDIS_DB picks
# another so that two test runs on one machine do not flush each other.
TEST_REDIS_DB = int(os.environ.get("VRDAGGER_TEST_REDIS_DB", "15"))


@contextlib.contextmanager
def redis_server() -> Iterator[str]:
    """Yield a Redis URL: database TEST_REDIS_DB (15) of the running server on 6379, or a private redis-server on
    a free port."""
    if port_open(6379):
        yield f"redis://127.0.0.1:6379/{TEST_REDIS_DB}"
        return
    binary = shutil.which("redis-server")
    if binary is None:
        raise RuntimeError("redis-server is not installed (make test installs the Debian package redis-server)")
    port = free_port()
    with tempfile.TemporaryDirectory(prefix="vrdagger-redis-") as workdir:
        process = subprocess.Popen(
            [binary, "--bind", "127.0.0.1", "--port", str(port), "--save", "", "--appendonly", "no", "--dir", workdir],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
        )
        try:
            _wait_for(lambda: port_open(port), 20, "redis-server")
            yield f"redis://127.0.0.1:{port}/0"
        finally:
            process.terminate()
            process.wait(timeout=10)


def _pg_bin(name: str) -> str | None:
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    return found[-1] if found else shutil.which(name)


@contextlib.contextmanager
def postgres_server() -> Iterator[str]:
    """Yield a URL of a fresh, empty PostgreSQL database, dropped afterwards.

    Uses the server on 5432 if one answers (Debian's cluster, trust auth on loopback); otherwise initialises
    and starts a private cluster on a free port as the `postgres` system user.
    """
    import psycopg
    from psycopg import sql

    name = f"vrdagger_test_{uuid.uuid4().hex[:10]}"
    create = sql.SQL("CREATE DATABASE {}").format(sql.Identifier(name))
    drop = sql.SQL("DROP DATABASE IF EXISTS {} WITH (FORCE)").format(sql.Identifier(name))
    if port_open(5432):
        admin = "postgresql://postgres@127.0.0.1:5432/postgres"
        with psycopg.connect(admin, autocommit=True) as connection:
            connection.execute(create)
        try:
            yield f"postgresql+psycopg://postgres@127.0.0.1:5432/{name}"
        finally:
            with psycopg.connect(admin, autocommit=True) as connection:
                connection.execute(drop)
        return

    initdb, postgres = _pg_bin("initdb"), _pg_bin("postgres")
    if initdb is None or postgres is None:
        raise RuntimeError("PostgreSQL is not installed (make test installs the Debian package postgresql)")
    port = free_port()
    workdir = Path(tempfile.mkdtemp(prefix="vrdagger-pg-"))
    run_as = [] if os.geteuid() != 0 else ["runuser", "-u", "postgres", "--"]
    if run_as:
        shutil.chown(workdir, "postgres")
    subprocess.run(
        [*run_as, initdb, "-D", str(workdir / "data"), "-U", "postgres", "--auth=trust"],
        check=True,
        capture_output=True,
    )
    process = subprocess.Popen(
        [
            *run_as,
            postgres,
            "-D",
            str(workdir / "data"),
            "-p",
            str(port),
            "-c",
            "listen_addresses=127.0.0.1",
            "-k",
            str(workdir),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
    )
    try:
        _wait_for(lambda: port_open(port), 30, "postgres")
        admin = f"postgresql://postgres@127.0.0.1:{port}/postgres"
        _wait_for(lambda: _can_connect(admin), 30, "postgres accepting connections")
        with psycopg.connect(admin, autocommit=True) as connection:
            connection.execute(create)
        yield f"postgresql+psycopg://postgres@127.0.0.1:{port}/{name}"
    finally:
        process.terminate()
        process.wait(timeout=20)
        shutil.rmtree(workdir, ignore_errors=True)


def _can_connect(url: str) -> bool:
    import psycopg

    try:
        psycopg.connect(url, connect_timeout=2).close()
        return True
    except psycopg.OperationalError:
        return False


def flush_redis(url: str) -> None:
    """Empty the Redis database `url` names: what one test left queued (a workflow's tail, a dead worker's
    unacknowledged task) must not reach the next test's workers."""
    import redis

    client = redis.Redis.from_url(url)
    try:
        client.flushdb()
    finally:
        client.close()
