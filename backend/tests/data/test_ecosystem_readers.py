"""The exports read the way the learning libraries read them. Neither library installs beside torch 2.13 here
(Diffusion Policy is no package and pins zarr 2; robomimic's file utilities import torchvision, whose PyPI
wheels link CUDA torch), so each test repeats, step by step, the reads that library's loader makes, and fails
where that loader would: Diffusion Policy's `ReplayBuffer.copy_from_path` (zarr 2 layout, meta and data groups,
episode_ends, one time axis, chunks and compressors it copies as they are), robomimic's `file_utils`
(`get_env_metadata_from_dataset`, `get_shape_metadata_from_dataset`, `create_hdf5_filter_key`) and its
`SequenceDataset` (demos by index, `num_samples`, filter keys under `mask/`)."""

from __future__ import annotations

import json
import numbers
from pathlib import Path

import h5py
import numcodecs
import numpy as np
import simdata
import zarr

from vrdagger.data.episodes import ExportFilter
from vrdagger.data.exports import export


def _record(store, database) -> list[int]:
    lengths = [20, 12, 24]
    simdata.record(store, database, lengths[0], kind="demo", human_from=0, task_id=None)
    simdata.record(store, database, lengths[1], kind="rollout", success=False)
    simdata.record(store, database, lengths[2], kind="demo", human_from=0, task_id=None)
    return lengths


def test_diffusion_policy_replay_buffer_reads(store, database, tmp_path: Path):
    lengths = _record(store, database)
    out = export(store, database, "diffusion_zarr", ExportFilter(), tmp_path / "out", name="ds")
    # zarr 2 on disk, which the zarr 2.x Diffusion Policy pins opens: .zgroup / .zarray, no zarr.json
    for group in (out, out / "data", out / "meta"):
        assert json.loads((group / ".zgroup").read_text())["zarr_format"] == 2
    assert not list(out.rglob("zarr.json"))
    # copy_from_path: zarr.open(path, "r"), then copy_from_store: meta arrays (0-d as np.array), data arrays whole
    src_root = zarr.open(str(out), mode="r")
    assert isinstance(src_root, zarr.Group)
    meta_group, data_group = src_root["meta"], src_root["data"]
    assert isinstance(meta_group, zarr.Group) and isinstance(data_group, zarr.Group)
    meta = {k: (np.array(v) if len(v.shape) == 0 else v[:]) for k, v in meta_group.arrays()}
    data = {k: np.asarray(v[:]) for k, v in data_group.arrays()}
    # ReplayBuffer.__init__: data, meta, meta/episode_ends; every data array as long as the last episode end
    ends = np.asarray(meta["episode_ends"])
    assert ends.dtype == np.int64 and ends.ndim == 1
    np.testing.assert_array_equal(ends, np.cumsum(lengths))
    assert {"action", "state"} <= set(data)
    for key, value in data.items():
        assert value[: ends[-1]].shape[0] == ends[-1], key
    # its episode_lengths (np.diff with a leading 0) and n_steps
    np.testing.assert_array_equal(np.diff(np.insert(ends, 0, 0)), lengths)
    # copy without recompression compares chunks and compressor, and check_chunks_compatible asserts the chunks
    for key, array in data_group.arrays():
        spec = json.loads((out / "data" / key / ".zarray").read_text())
        assert len(spec["chunks"]) == len(spec["shape"]) and all(
            isinstance(c, numbers.Integral) and int(c) > 0 for c in spec["chunks"]
        ), key
        if spec["compressor"] is not None:
            numcodecs.get_codec(spec["compressor"])  # a codec numcodecs knows
        assert tuple(spec["shape"]) == array.shape


def test_robomimic_file_utils_reads(store, database, tmp_path: Path):
    lengths = _record(store, database)
    path = export(store, database, "robomimic", ExportFilter(), tmp_path / "out", name="ds")
    with h5py.File(path, "r") as f:
        # get_env_metadata_from_dataset: json.loads(f["data"].attrs["env_args"]) with its three keys
        env_meta = json.loads(f["data"].attrs["env_args"])  # type: ignore[arg-type]
        assert {"env_name", "type", "env_kwargs"} <= set(env_meta) and isinstance(env_meta["env_kwargs"], dict)
        # get_shape_metadata_from_dataset: the first demo's actions width and each obs key's shape[1:]
        demo_id = list(f["data"].keys())[0]  # type: ignore[union-attr]
        actions = f[f"data/{demo_id}/actions"]
        assert isinstance(actions, h5py.Dataset) and actions.ndim == 2 and actions.shape[1] > 0
        obs = f[f"data/{demo_id}/obs"]
        assert isinstance(obs, h5py.Group) and len(obs) > 0
        for key in obs:
            assert obs[key].shape[0] == actions.shape[0], key  # type: ignore[union-attr]
        # SequenceDataset: demos sorted by their index (int(name[5:])), each with num_samples = its length
        demos = sorted(f["data"].keys(), key=lambda name: int(name[5:]))  # type: ignore[union-attr]
        assert [int(f[f"data/{d}"].attrs["num_samples"]) for d in demos] == lengths  # type: ignore[arg-type]
        for d in demos:
            assert f[f"data/{d}/actions"].shape[0] == f[f"data/{d}"].attrs["num_samples"]  # type: ignore[union-attr]
        # filter keys: mask/<key> is an array of byte strings naming demos that exist
        for key in f["mask"]:  # type: ignore[union-attr]
            names = [name.decode("utf-8") for name in f[f"mask/{key}"][:]]  # type: ignore[index]
            assert set(names) <= set(demos), key
    # create_hdf5_filter_key writes a new mask as robomimic does, and the file still reads
    with h5py.File(path, "a") as f:
        f["mask/first_two"] = np.array(demos[:2], dtype="S")
    with h5py.File(path, "r") as f:
        assert [n.decode() for n in f["mask/first_two"][:]] == demos[:2]  # type: ignore[index]
