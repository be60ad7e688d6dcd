"""Persistence of the learned weight rho1, so that nothing learned is lost by a crash or restart.

The file is a small self-describing JSON object::

    {"format": "amos-ros rho1", "version": 1, "rho1": 0.7}

``save`` replaces the file atomically (temporary file in the same directory, fsync, rename, fsync
of the directory): after a crash the file holds either the old or the new value, never a mix.
``load`` never raises for a bad file: it moves the file aside (``<name>.corrupt``,
``<name>.corrupt.1``, ...) so that it can be inspected, and reports why.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from amos_common.validation import finite

FORMAT_TAG = "amos-ros rho1"
FORMAT_VERSION = 1
#: A valid file is a few dozen bytes; anything much larger is not ours.
MAX_FILE_BYTES = 64 * 1024
CORRUPT_SUFFIX = ".corrupt"
#: What a temporary file of a save ends with (it is renamed into place once written).
TEMPORARY_SUFFIX = ".tmp"


@dataclass(frozen=True)
class LoadResult:
    """What ``WeightStore.load`` found."""

    rho1: float | None
    """The stored value; None when there is no file or the file was bad."""
    problem: str | None
    """Why the file was bad or unreadable; None when it was fine or absent."""
    moved_to: Path | None
    """Where the bad file was moved aside; None when it was not moved (or could not be)."""


class _CorruptFileError(Exception):
    pass


def _reject_constant(name: str) -> float:
    raise _CorruptFileError(f"rho1 must be a finite number, the file holds {name}")


def _parse(text: str) -> float:
    try:
        content = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as error:
        raise _CorruptFileError(f"not valid JSON ({error})") from None
    if not isinstance(content, dict):
        raise _CorruptFileError(f"expected a JSON object, found {type(content).__name__}")
    if content.get("format") != FORMAT_TAG:
        raise _CorruptFileError(f"format is {content.get('format')!r}, expected {FORMAT_TAG!r}")
    version = content.get("version")
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise _CorruptFileError(
            f"version is {version!r}, this program reads version {FORMAT_VERSION}"
        )
    if "rho1" not in content:
        raise _CorruptFileError("no rho1 in the file")
    try:
        return finite("rho1", content["rho1"])
    except ValueError:
        raise _CorruptFileError(
            f"rho1 must be a finite number, the file holds {content['rho1']!r}"
        ) from None


#: Where a bring-up stores rho1 unless told otherwise: $ROS_HOME/amos/<namespace>/rho1.json,
#: beside ROS's own logs (ROS_HOME defaults to ~/.ros, as ROS's does).
WEIGHT_FILE_NAME = "rho1.json"


def default_weight_file(namespace: str, environ: Mapping[str, str] | None = None) -> Path:
    """The file a bring-up keeps the weight of the graph in ``namespace`` in (``/fleet/robot1``
    -> $ROS_HOME/amos/fleet/robot1/rho1.json; the root namespace -> $ROS_HOME/amos/rho1.json)."""
    environ = os.environ if environ is None else environ
    home = environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    parts = [part for part in namespace.split("/") if part]
    if any(part in (".", "..") for part in parts):
        raise ValueError(f"a namespace has no . or .. parts, got {namespace!r}")
    return Path(home, "amos", *parts, WEIGHT_FILE_NAME)


class WeightStore:
    """Load and atomically save rho1 in one file."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        if not os.fspath(path):
            raise ValueError("the weight file path must not be empty")
        self.path = Path(path)

    def load(self) -> LoadResult:
        """Read rho1. A missing file gives ``LoadResult(None, None, None)``.

        A file that cannot be read, is not valid JSON, lacks the format tag or version, or lacks a
        finite rho1 (this includes a directory in its place) is moved aside and reported, with
        rho1 None. Temporary files a killed save left beside it (written, never renamed into
        place) are removed: the file itself still holds the last value saved whole.
        """
        self._remove_stale_temporaries()
        if not os.path.lexists(self.path):
            return LoadResult(None, None, None)
        try:
            rho1 = _parse(self._read_text())
        except _CorruptFileError as error:
            return self._set_aside(f"{self.path} is corrupt: {error}")
        except OSError as error:
            return self._set_aside(f"{self.path} is unreadable: {error.strerror or error}")
        return LoadResult(rho1, None, None)

    def save(self, rho1: float) -> None:
        """Store rho1, replacing the old file atomically; creates the parent directories.

        Raises ValueError for a non-finite rho1 and OSError when the file cannot be written; the
        old file is then untouched and no temporary file is left behind.
        """
        content = {"format": FORMAT_TAG, "version": FORMAT_VERSION, "rho1": finite("rho1", rho1)}
        data = (json.dumps(content) + "\n").encode("utf-8")
        directory = self.path.parent
        directory.mkdir(parents=True, exist_ok=True)
        descriptor, temporary = tempfile.mkstemp(
            dir=directory, prefix=self._temporary_prefix(), suffix=TEMPORARY_SUFFIX
        )
        try:
            with os.fdopen(descriptor, "wb") as stream:
                stream.write(data)
                stream.flush()
                os.fsync(stream.fileno())
            os.replace(temporary, self.path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            raise
        _fsync_directory(directory)

    def _temporary_prefix(self) -> str:
        return f".{self.path.name}."

    def _remove_stale_temporaries(self) -> None:
        directory = self.path.parent
        if not directory.is_dir():
            return
        for stale in directory.glob(f"{self._temporary_prefix()}*{TEMPORARY_SUFFIX}"):
            with contextlib.suppress(OSError):
                stale.unlink()

    def _read_text(self) -> str:
        if self.path.is_dir():
            raise _CorruptFileError("a directory is in the place of the file")
        with open(self.path, "rb") as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
        if len(data) > MAX_FILE_BYTES:
            raise _CorruptFileError(f"larger than {MAX_FILE_BYTES} bytes")
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError:
            raise _CorruptFileError("not UTF-8 text") from None

    def _set_aside(self, problem: str) -> LoadResult:
        target = self._free_corrupt_name()
        try:
            os.rename(self.path, target)
        except OSError as error:
            return LoadResult(
                None, f"{problem}; could not move it aside: {error.strerror or error}", None
            )
        return LoadResult(None, problem, target)

    def _free_corrupt_name(self) -> Path:
        candidate = self.path.with_name(self.path.name + CORRUPT_SUFFIX)
        number = 0
        while os.path.lexists(candidate):
            number += 1
            candidate = self.path.with_name(f"{self.path.name}{CORRUPT_SUFFIX}.{number}")
        return candidate


def _fsync_directory(directory: Path) -> None:
    # Makes the rename itself durable; without it a power cut could bring back the old file.
    descriptor = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)
