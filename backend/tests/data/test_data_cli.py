"""`vrdagger dataset ...` (the typer app the main CLI mounts), on a real database and store."""

from __future__ import annotations

import json

import numpy as np
import simdata
import zarr
from typer.testing import CliRunner

from vrdagger.data.cli import dataset_app

runner = CliRunner()


def _env(store, database_url):
    return {"DATA_DIR": str(store.data_dir), "DATABASE_URL": database_url}


def test_export_stats_verify(store, database, database_url, tmp_path):
    simdata.record(store, database, 20, kind="demo", human_from=0, cameras=False)
    simdata.record(store, database, 15, kind="rollout", cameras=False, success=False)
    env = _env(store, database_url)
    result = runner.invoke(
        dataset_app,
        ["export", "diffusion_zarr", "--out", str(tmp_path / "out"), "--kind", "demo", "--name", "demos"],
        env=env,
    )
    assert result.exit_code == 0, result.output
    ends = zarr.open_group(str(tmp_path / "out" / "demos.zarr"), mode="r")["meta/episode_ends"]
    assert isinstance(ends, zarr.Array)
    assert np.asarray(ends[:]).tolist() == [20]
    result = runner.invoke(dataset_app, ["stats", "--group-by", "kind"], env=env)
    assert result.exit_code == 0
    assert {g["group"]["kind"]: g["episodes"] for g in json.loads(result.output)} == {"demo": 1, "rollout": 1}
    assert runner.invoke(dataset_app, ["verify"], env=env).exit_code == 0


def test_bad_input_is_one_line_and_exit_1(store, database, database_url, tmp_path):
    env = _env(store, database_url)
    for args, message in [
        (["export", "csv", "--out", str(tmp_path)], "unknown format 'csv'"),
        (["export", "lerobot", "--out", str(tmp_path), "--kind", "dance"], "bad filter kind"),
        (["export", "lerobot", "--out", str(tmp_path), "--name", "../x"], "bad name"),
        (["export", "lerobot", "--out", str(tmp_path)], "matches no episodes"),
        (["stats", "--group-by", "colour"], "unknown group 'colour'"),
    ]:
        result = runner.invoke(dataset_app, args, env=env)
        assert result.exit_code == 1, (args, result.output)
        lines = [line for line in result.output.splitlines() if line.startswith("error:")]
        assert len(lines) == 1 and message in lines[0], (args, result.output)
