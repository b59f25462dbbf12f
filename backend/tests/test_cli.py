"""The CLI as a user runs it: a real process, real exit codes, one line on failure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from vrdagger.data.migrate import head_revision

VRDAGGER = [sys.executable, "-m", "vrdagger.cli"]


def _run(args, env_extra, tmp_path: Path):
    env = {**os.environ, "DATA_DIR": str(tmp_path / "var" / "data"), **env_extra}
    return subprocess.run([*VRDAGGER, *args], capture_output=True, text=True, env=env, timeout=120)


def test_version(tmp_path):
    result = _run(["version"], {}, tmp_path)
    assert result.returncode == 0
    assert result.stdout.splitlines()[0].startswith("vrdagger ")
    assert "mujoco 4." in result.stdout and "torch 2.13.0" in result.stdout


def test_the_command_line_starts_without_torch_or_mujoco():
    """Every command starts in a second or so (`vrdagger client` on an operator's laptop, `vrdagger users add`):
    the commands that simulate or train load MuJoCo and torch when they run, not when `vrdagger` starts (they took
    6 s of every start before)."""
    probe = "import sys, vrdagger.cli, vrdagger.live.client; vrdagger.cli._mount_subcommands(); "
    probe += "print(sorted({'mujoco', 'torch'} & set(sys.modules)))"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_db_upgrade(tmp_path):
    result = _run(["db", "upgrade"], {}, tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"at revision {head_revision()}" in result.stdout
    assert (tmp_path / "var" / "vrdagger.db").exists()


def test_db_upgrade_bad_url_is_one_line_and_exit_1(tmp_path):
    result = _run(["db", "upgrade"], {"DATABASE_URL": "nosuchdriver://x/y"}, tmp_path)
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: migration to head failed")


def test_hand_check_reports_the_retargeting_error(tmp_path):
    result = _run(["hand", "check", "xhand_right"], {}, tmp_path)
    assert result.returncode == 0, result.stderr
    line = next(line for line in result.stdout.splitlines() if "retargeting error" in line)
    mean_mm = float(line.split("mean ")[1].split(" mm")[0])
    assert mean_mm < 2.0  # the standard motion is reachable: a sound spec retargets it almost exactly


def test_hand_check_unknown_spec_is_one_line_and_exit_1(tmp_path):
    result = _run(["hand", "check", str(tmp_path / "nope.yaml")], {}, tmp_path)
    assert result.returncode == 1
    assert len(result.stderr.strip().splitlines()) == 1 and "no such spec file" in result.stderr


def test_policy_commands_are_mounted_and_refuse_bad_input(tmp_path):
    result = _run(["train", "--task", "nope"], {}, tmp_path)
    assert result.returncode == 1
    assert result.stderr.strip().splitlines()[-1] == "error: unknown task 'nope'; known tasks: drawer, pan, valve"
    for command in ("evaluate", "score"):
        assert _run([command, "--help"], {}, tmp_path).returncode == 0
