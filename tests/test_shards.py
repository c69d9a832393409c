"""Frame shards: a damaged shard is an error that names it, and a resumed collection
checks each shard it keeps instead of trusting the file name."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from autoencoder.data import (
    FrameDataset,
    ShardError,
    check_shard,
    complete_shards,
    read_shard,
    shard_path,
    write_manifest,
    write_shard,
)

SHAPE = (6, 8, 3)


def shard_arrays(n, shape=SHAPE, seed=0):
    rng = np.random.default_rng(seed)
    return {"frames": rng.integers(0, 256, (n, *shape), dtype=np.uint8),
            "map": np.array(["loop"] * n), "pose": rng.normal(size=(n, 3)).astype(np.float32),
            "lane": rng.normal(size=(n, 3)).astype(np.float32),
            "tile": np.zeros((n, 2), np.int16), "source": np.array(["random"] * n)}


def collection(root, total=25, size=10, val_fraction=0.5):
    """A finished collection of ceil(total / size) shards, as the collector leaves it."""
    write_manifest(root, {"total_frames": total, "shard_size": size,
                          "val_fraction": val_fraction, "frame_shape": list(SHAPE)})
    paths = []
    for k in range(-(-total // size)):
        n = min(size, total - k * size)
        paths.append(write_shard(shard_path(root, k, val_fraction), **shard_arrays(n, seed=k)))
    return paths


@pytest.mark.parametrize("damage", ["empty", "truncated", "garbage"])
def test_a_damaged_shard_is_a_shard_error_naming_the_file(tmp_path, damage):
    path = write_shard(tmp_path / "shard_00000.npz", **shard_arrays(10))
    data = path.read_bytes()
    path.write_bytes({"empty": b"", "truncated": data[:len(data) // 2],
                      "garbage": b"not a zip at all"}[damage])
    with pytest.raises(ShardError, match="shard_00000.npz"):
        read_shard(path)


def test_a_shard_damaged_inside_its_compressed_frames_is_caught_on_a_full_read(tmp_path):
    path = write_shard(tmp_path / "shard_00000.npz", **shard_arrays(40))
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF  # inside the compressed frames; the zip index is intact
    path.write_bytes(bytes(data))
    with pytest.raises(ShardError, match="shard_00000.npz"):
        check_shard(path)


def test_a_shard_error_is_still_an_oserror_for_older_callers(tmp_path):
    path = tmp_path / "shard_00000.npz"
    path.write_bytes(b"")
    with pytest.raises(OSError):
        read_shard(path)


def test_a_shard_without_a_field_names_what_is_missing(tmp_path):
    path = tmp_path / "shard_00000.npz"
    arrays = shard_arrays(4)
    del arrays["lane"]
    np.savez_compressed(path, **arrays)
    with pytest.raises(ShardError, match=r"lacks fields \['lane'\]"):
        read_shard(path)


def test_check_shard_compares_frame_count_and_shape(tmp_path):
    path = write_shard(tmp_path / "shard_00000.npz", **shard_arrays(10))
    check_shard(path, 10, SHAPE)
    with pytest.raises(ShardError, match="holds 10 frames, the manifest says 20"):
        check_shard(path, 20, SHAPE)
    with pytest.raises(ShardError, match=r"shape \[6, 8, 3\], the manifest says \[60, 80, 3\]"):
        check_shard(path, 10, (60, 80, 3))


def test_the_dataset_names_a_truncated_shard(tmp_path):
    paths = collection(tmp_path)
    paths[0].write_bytes(paths[0].read_bytes()[:200])
    with pytest.raises(ShardError, match=str(paths[0].name)):
        FrameDataset(tmp_path, "train")


def test_the_dataset_refuses_a_shard_whose_fields_do_not_line_up(tmp_path):
    # read_shard alone accepted it: lane targets misaligned with their frames, silently.
    paths = collection(tmp_path)
    arrays = shard_arrays(10)
    arrays["lane"] = arrays["lane"][:3]
    paths[0].unlink()
    np.savez(paths[0], **arrays)
    with pytest.raises(ShardError, match=rf"{paths[0].name}: 10 frames but field lengths"):
        FrameDataset(tmp_path, "train")


def test_a_npy_under_a_shards_name_and_a_list_manifest_are_named(tmp_path):
    from autoencoder.data import read_manifest

    paths = collection(tmp_path)
    with open(paths[0], "wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(ShardError, match=rf"{paths[0].name} holds one ndarray"):
        read_shard(paths[0])
    (tmp_path / "manifest.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match=r"manifest.json holds a JSON list"):
        read_manifest(tmp_path)


def test_complete_shards_counts_a_good_collection(tmp_path):
    collection(tmp_path)
    assert complete_shards(tmp_path, 0.5) == 3


@pytest.mark.parametrize("damage", ["truncated", "empty", "overwritten_shorter",
                                    "overwritten_other_shape"])
def test_a_bad_shard_counts_as_missing_with_a_warning(tmp_path, caplog, damage):
    paths = collection(tmp_path)
    bad = paths[1]
    if damage == "truncated":
        bad.write_bytes(bad.read_bytes()[:-50])
    elif damage == "empty":
        bad.write_bytes(b"")
    elif damage == "overwritten_shorter":
        write_shard(bad, **shard_arrays(3))
    else:
        write_shard(bad, **shard_arrays(10, shape=(12, 16, 3)))
    with caplog.at_level(logging.WARNING):
        assert complete_shards(tmp_path, 0.5) == 1  # the collector starts again at shard 1
    assert str(bad) in caplog.text


def test_the_last_shorter_shard_matches_its_own_expected_count(tmp_path):
    paths = collection(tmp_path, total=25, size=10)
    assert len(read_shard(paths[-1])["frames"]) == 5
    assert complete_shards(tmp_path, 0.5) == 3


def test_shards_past_the_collection_are_not_counted(tmp_path):
    collection(tmp_path, total=20, size=10)
    write_shard(shard_path(tmp_path, 2, 0.5), **shard_arrays(10))  # left from a larger plan
    assert complete_shards(tmp_path, 0.5) == 2


def test_without_a_manifest_a_readable_shard_still_counts(tmp_path):
    collection(tmp_path)
    (tmp_path / "manifest.json").unlink()
    assert complete_shards(tmp_path, 0.5) == 3


def test_verify_false_trusts_the_file_names(tmp_path):
    paths = collection(tmp_path)
    paths[1].write_bytes(b"")
    assert complete_shards(tmp_path, 0.5, verify=False) == 3


def test_a_manifest_that_is_not_json_is_named(tmp_path):
    collection(tmp_path)
    (tmp_path / "manifest.json").write_text("{torn")
    with pytest.raises(ValueError, match="manifest.json"):
        complete_shards(tmp_path, 0.5)
    with pytest.raises(ValueError, match="manifest.json"):
        write_manifest(tmp_path, {"total_frames": 25})


def test_the_manifest_is_written_once_and_read_back(tmp_path):
    collection(tmp_path)
    assert json.loads((tmp_path / "manifest.json").read_text())["frame_shape"] == list(SHAPE)
