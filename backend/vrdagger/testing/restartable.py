"""Private Redis and PostgreSQL servers that a fault test may restart under a running deployment.

`testing.services` shares the machine's servers when they run; a test that restarts a server must never touch
those, so these always start their own, on a free port under a temporary directory, and leave nothing running:

    with private_redis() as redis, private_postgres() as postgres:
        ...  # a deployment on redis.url and postgres.url
        redis.restart(down_s=3)        # SIGKILL, then the same server on the same port and files
        postgres.restart()             # pg_ctl restart -m fast: every connection is cut
        postgres.shut_down(); ...; postgres.start_again()   # an outage as long as the test needs
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from vrdagger.testing.services import _can_connect, _pg_bin, _wait_for, free_port, port_open


class PrivateRedis:
    """redis-server as the compose file runs it (append-only file on), fsync on every write so that a SIGKILL
    loses nothing that was acknowledged: the broker's queued tasks and a chord's counters survive the restart."""

    def __init__(self, workdir: Path):
        self.workdir, self.port = workdir, free_port()
        self.url = f"redis://127.0.0.1:{self.port}/0"
        self.process: subprocess.Popen | None = None

    def start(self) -> None:
        binary = shutil.which("redis-server")
        if binary is None:
            raise RuntimeError("redis-server is not installed (make test installs the Debian package redis-server)")
        options = ["--bind", "127.0.0.1", "--port", str(self.port), "--dir", str(self.workdir), "--save", ""]
        options += ["--appendonly", "yes", "--appendfsync", "always"]
        # no parent-death signal: it is bound to the forking thread, and a test may restart from any thread
        self.process = subprocess.Popen([binary, *options], stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        _wait_for(lambda: port_open(self.port), 20, "redis-server")

    def kill(self) -> None:
        """SIGKILL: no shutdown, every client's connection is cut at once."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(10)

    def restart(self, down_s: float) -> None:
        self.kill()
        time.sleep(down_s)
        self.start()

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(10)


class PrivatePostgres:
    """A PostgreSQL cluster of its own (initdb in a temporary directory), driven by pg_ctl."""

    def __init__(self, workdir: Path):
        self.workdir, self.port = workdir, free_port()
        self.data = workdir / "data"
        self.url = f"postgresql+psycopg://postgres@127.0.0.1:{self.port}/vrdagger"
        self._run_as = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []

    def _pg_ctl(self, *args: str) -> None:
        pg_ctl = _pg_bin("pg_ctl")
        if pg_ctl is None:
            raise RuntimeError("PostgreSQL is not installed (make test installs the Debian package postgresql)")
        options = f"-p {self.port} -c listen_addresses=127.0.0.1 -k {self.workdir}"
        log = self.workdir / "postgres.log"
        subprocess.run(
            [*self._run_as, pg_ctl, "-D", str(self.data), "-l", str(log), "-o", options, "-w", "-t", "60", *args],
            check=True,
            capture_output=True,
        )

    def start(self) -> None:
        initdb = _pg_bin("initdb")
        if initdb is None:
            raise RuntimeError("PostgreSQL is not installed (make test installs the Debian package postgresql)")
        if self._run_as:
            shutil.chown(self.workdir, "postgres")
        subprocess.run(
            [*self._run_as, initdb, "-D", str(self.data), "-U", "postgres", "--auth=trust"],
            check=True,
            capture_output=True,
        )
        self._pg_ctl("start")
        admin = f"postgresql://postgres@127.0.0.1:{self.port}/postgres"
        _wait_for(lambda: _can_connect(admin), 30, "postgres accepting connections")
        import psycopg

        with psycopg.connect(admin, autocommit=True) as connection:
            connection.execute("CREATE DATABASE vrdagger")

    def restart(self) -> None:
        """A fast shutdown (every session is disconnected, open transactions roll back), then start again."""
        self._pg_ctl("restart", "-m", "fast")

    def shut_down(self) -> None:
        """A fast shutdown; `start_again` brings the same cluster back on its port."""
        self._pg_ctl("stop", "-m", "fast")

    def start_again(self) -> None:
        self._pg_ctl("start")

    def stop(self) -> None:
        with contextlib.suppress(subprocess.CalledProcessError):
            self._pg_ctl("stop", "-m", "immediate")


@contextlib.contextmanager
def private_redis() -> Iterator[PrivateRedis]:
    with tempfile.TemporaryDirectory(prefix="vrdagger-redis-") as workdir:
        server = PrivateRedis(Path(workdir))
        server.start()
        try:
            yield server
        finally:
            server.stop()


@contextlib.contextmanager
def private_postgres() -> Iterator[PrivatePostgres]:
    workdir = Path(tempfile.mkdtemp(prefix="vrdagger-pg-"))
    server = PrivatePostgres(workdir)
    try:
        server.start()
        yield server
    finally:
        server.stop()
        shutil.rmtree(workdir, ignore_errors=True)
