"""lfd_envs.storage: files honour the umask."""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from lfd_envs import storage
from lfd_envs.storage import save_arrays, write_json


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
