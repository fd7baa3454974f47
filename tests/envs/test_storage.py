"""lfd_envs.storage: files honour the umask; unreadable datasets are refused by name."""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from lfd_envs import storage
from lfd_envs.storage import load_arrays, save_arrays, write_json


@pytest.fixture
def restore_umask() -> Iterator[None]:
    """The process's umask restored after a test that sets it."""
    previous = os.umask(0o022)
    os.umask(previous)
    yield
    os.umask(previous)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_written_files_get_the_permissions_open_would_give(
    tmp_path: Path, restore_umask: None, mask: int
) -> None:
    """``0o666`` less the umask, as a file made by ``open()`` (independent evidence).

    Before, every file was ``0o600`` (``tempfile.mkstemp``): a shared results folder was
    unreadable to colleagues under the usual umask 022.
    """
    os.umask(mask)
    written = [
        write_json(tmp_path / "run.json", {"a": 1}),
        save_arrays(tmp_path / "data", {"x": np.zeros(2)}, {"kind": "k"}),
        write_json(tmp_path / "run.json", {"a": 2}),  # a replaced file: the same
    ]
    with open(tmp_path / "plain.txt", "w"):
        pass
    assert _mode(tmp_path / "plain.txt") == 0o666 & ~mask
    for path in written:
        assert _mode(path) == 0o666 & ~mask, oct(_mode(path))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.npz", "plain.txt", "run.json"]


def test_a_taken_temporary_name_is_skipped_and_a_failed_write_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    names = iter(["a", "a", "b"])
    monkeypatch.setattr(storage.secrets, "token_hex", lambda _: next(names))
    (tmp_path / ".run.json.a.tmp").write_text("someone else's")
    write_json(tmp_path / "run.json", [1])
    assert json.loads((tmp_path / "run.json").read_text()) == [1]
    assert (tmp_path / ".run.json.a.tmp").read_text() == "someone else's"
    monkeypatch.setattr(storage.secrets, "token_hex", lambda _: "a")
    with pytest.raises(FileExistsError, match=r"no free temporary name beside .*run.json"):
        write_json(tmp_path / "run.json", [2])

    def fail(handle: object) -> None:
        raise RuntimeError("disk full")

    monkeypatch.undo()
    with pytest.raises(RuntimeError, match="disk full"):
        storage.atomic_write(tmp_path / "other.bin", fail)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".run.json.a.tmp", "run.json"]


# ------------------------------------------------------------ unreadable files
@pytest.fixture
def dataset(tmp_path: Path) -> Path:
    arrays = {"x": np.arange(2000.0), "y": np.ones((30, 40))}
    return save_arrays(tmp_path / "good", arrays, {"kind": "demo"})


def test_a_good_dataset_reads_back(dataset: Path) -> None:
    arrays, metadata = load_arrays(dataset, kind="demo")
    assert arrays["x"].tolist() == list(range(2000)) and metadata["kind"] == "demo"


def _corrupt(dataset: Path, what: str) -> Path:
    """A file beside ``dataset`` that is not one of the package's datasets."""
    target = dataset.with_name(f"{what}.npz")
    content = dataset.read_bytes()
    if what == "truncated":
        target.write_bytes(content[: len(content) // 2])
    elif what == "random":
        target.write_bytes(np.random.default_rng(0).bytes(300))
    elif what == "empty":
        target.write_bytes(b"")
    elif what == "plain":
        np.savez(target, x=np.zeros(3))
    elif what == "npy":
        np.save(target.with_suffix(".npy"), np.zeros(3))
        target = target.with_suffix(".npy")
    elif what == "bad-metadata":
        np.savez(target, __metadata__=np.frombuffer(b"{not json", dtype=np.uint8))
    elif what == "list-metadata":
        np.savez(target, __metadata__=np.frombuffer(b"[]", dtype=np.uint8))
    return target


@pytest.mark.parametrize(
    ("what", "reason"),
    [
        ("truncated", r"not a readable \.npz archive .*BadZipFile"),
        ("random", r"not a readable \.npz archive .*ValueError"),  # numpy's pickle advice
        ("empty", r"not a readable \.npz archive .*EOFError"),
        ("plain", r"it has no lfd_envs metadata \(a plain \.npz archive\)$"),
        ("npy", r"it is a single \.npy array, not an \.npz archive$"),
        ("bad-metadata", r"not a readable \.npz archive .*JSONDecodeError"),
        ("list-metadata", r"its metadata is a list, not a mapping$"),
    ],
)
def test_a_file_that_is_no_dataset_is_a_value_error_naming_it(
    dataset: Path, what: str, reason: str
) -> None:
    """Before: ``zipfile.BadZipFile`` (truncated), numpy's ``allow_pickle`` advice without
    the file's name (random bytes), ``EOFError`` (empty)."""
    path = _corrupt(dataset, what)
    with pytest.raises(ValueError, match=rf"^{path} is not a dataset of lfd_envs: {reason}"):
        load_arrays(path)


def test_a_missing_file_stays_a_file_not_found_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nothing.npz"):
        load_arrays(tmp_path / "nothing.npz")
