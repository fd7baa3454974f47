"""One place where files are written and read: atomic writes, JSON, npz with metadata.

* :func:`atomic_write` writes through a temporary file, fsyncs and renames, so that a
  reader never sees a half-written file and a crash leaves the previous one;
  :func:`write_json` writes JSON that way (numpy types converted by :func:`to_jsonable`).
* Every dataset of the package is a dict of arrays plus metadata (kind, seed,
  parameters, the package's format version): :func:`save_arrays` writes them into one
  ``.npz`` whose ``__metadata__`` entry holds the metadata as JSON; :func:`load_arrays`
  reads them back and checks the kind and the format version.
"""

from __future__ import annotations

import enum
import hashlib
import json
import os
import secrets
import zipfile
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

#: Version of the on-disk layout; bumped when it changes meaning.
FORMAT_VERSION = 1
_METADATA_KEY = "__metadata__"


def to_jsonable(value: Any) -> Any:
    """Numpy scalars/arrays, tuples, enums and mappings as JSON types; others as ``repr``."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, enum.Enum):
        return to_jsonable(value.value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return repr(value)


def atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """Write ``path`` through ``write(handle)`` into a temporary file, fsync, then rename.

    A reader never sees a half-written file; on error nothing is left behind. The file's
    permissions are those ``open()`` gives a new file, ``0o666`` less the process's
    umask (``0o644`` under the usual umask 022), so that a shared results folder stays
    readable; ``tempfile.mkstemp`` would make it ``0o600``.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    descriptor, temporary = _create_temporary(path)
    try:
        with os.fdopen(descriptor, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return path


def _create_temporary(path: Path) -> tuple[int, Path]:
    """A new file beside ``path`` (``.<name>.<random>.tmp``), opened for writing.

    Created with mode ``0o666``, which the kernel reduces by the umask, as ``open()``
    does; asking for the umask instead (``os.umask``) would change it for every thread
    for a moment. ``O_EXCL`` makes the name ours alone, as ``mkstemp`` does.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        temporary = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
        try:
            return os.open(temporary, flags, 0o666), temporary
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {path} after 100 attempts")


def write_json(path: str | os.PathLike[str], payload: Any, *, indent: int | None = 2) -> Path:
    """Write ``payload`` (through :func:`to_jsonable`) as JSON to ``path``, atomically.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    text = json.dumps(to_jsonable(payload), indent=indent, allow_nan=True).encode()
    return atomic_write(Path(path), lambda handle: handle.write(text))


def save_arrays(
    path: str | os.PathLike[str], arrays: Mapping[str, NDArray[Any]], metadata: Mapping[str, Any]
) -> Path:
    """Write ``arrays`` and ``metadata`` (needs a ``"kind"``) to ``path`` (``.npz`` added).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    if "kind" not in metadata:
        raise ValueError("metadata must name the dataset's 'kind'")
    if _METADATA_KEY in arrays:
        raise ValueError(f"{_METADATA_KEY!r} is reserved")
    target = Path(path)
    if target.suffix != ".npz":
        target = target.with_name(target.name + ".npz")
    text = np.frombuffer(json.dumps(_stored_metadata(metadata)).encode(), dtype=np.uint8)
    contents: dict[str, Any] = {_METADATA_KEY: text, **dict(arrays)}
    return atomic_write(target, lambda handle: np.savez_compressed(handle, **contents))


def dataset_digest(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a :func:`save_arrays` file's content: its metadata and arrays, in key order.

    The same arrays and metadata give the same digest whatever the compression wrote, so
    a dataset rebuilt deterministically keeps its digest.
    """
    arrays, metadata = load_arrays(path)
    return content_digest(arrays, metadata)


def content_digest(arrays: Mapping[str, NDArray[Any]], metadata: Mapping[str, Any]) -> str:
    """SHA-256 of arrays and metadata as :func:`save_arrays` would store them.

    Equals :func:`dataset_digest` of the file :func:`save_arrays` writes from the same
    arguments: the metadata goes through the same JSON (with the format version) and
    every array is hashed with its dtype and shape, in key order.
    """
    stored = json.loads(json.dumps(_stored_metadata(metadata)))
    digest = hashlib.sha256(json.dumps(stored, sort_keys=True).encode())
    for key in sorted(arrays):
        array = np.ascontiguousarray(arrays[key])
        digest.update(f"{key}:{array.dtype.str}:{array.shape}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def _stored_metadata(metadata: Mapping[str, Any]) -> dict[str, Any]:
    """The metadata as stored: JSON types and the format version."""
    return {**to_jsonable(metadata), "format_version": FORMAT_VERSION}


def load_arrays(
    path: str | os.PathLike[str], *, kind: str | None = None
) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """Read a file written by :func:`save_arrays`.

    Parameters
    ----------
    path : path
        The ``.npz`` file.
    kind : str, optional
        The expected ``metadata["kind"]``.

    Raises
    ------
    FileNotFoundError
        If there is no file at ``path`` (other ``OSError``, such as a permission, too).
    ValueError
        Naming the file, if it is not a dataset of this package (not an ``.npz`` archive
        at all, truncated or corrupt, without the package's metadata), or is of another
        kind or format version.
    """
    try:
        loaded = np.load(Path(path), allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise _NotADataset("it is a single .npy array, not an .npz archive")
        with loaded as archive:
            if _METADATA_KEY not in archive.files:
                raise _NotADataset("it has no lfd_envs metadata (a plain .npz archive)")
            metadata = json.loads(archive[_METADATA_KEY].tobytes().decode())
            arrays = {key: np.array(archive[key]) for key in archive.files if key != _METADATA_KEY}
        if not isinstance(metadata, dict):
            raise _NotADataset(f"its metadata is a {type(metadata).__name__}, not a mapping")
    except _NotADataset as error:
        raise ValueError(f"{path} is not a dataset of lfd_envs: {error}") from None
    except (zipfile.BadZipFile, zlib.error, EOFError, ValueError) as error:
        # numpy reads what is not an archive as a pickle, refused with its advice to
        # allow pickles (or reports no data, for an empty file): not this package's file.
        raise ValueError(
            f"{path} is not a dataset of lfd_envs: not a readable .npz archive (empty, "
            f"truncated or not written by lfd_envs.storage.save_arrays; "
            f"{type(error).__name__}: {str(error)[:120]})"
        ) from None
    if metadata.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{path} has format version {metadata.get('format_version')}, expected {FORMAT_VERSION}"
        )
    if kind is not None and metadata.get("kind") != kind:
        raise ValueError(f"{path} holds a {metadata.get('kind')!r} dataset, expected {kind!r}")
    return arrays, metadata


class _NotADataset(Exception):
    """An archive that numpy reads but that is no dataset of this package (a reason)."""
