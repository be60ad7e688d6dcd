"""Behaviour of the rho1 weight file: nothing learned is ever lost."""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path

import pytest
from amos_learning import weight_store
from amos_learning.weight_store import LoadResult, WeightStore
from amos_testing import unprivileged, world_reachable_dir

VALID_CONTENT = {"format": "amos-ros rho1", "version": 1, "rho1": 0.7}


def files_in(directory: Path) -> set[str]:
    return {entry.name for entry in directory.iterdir()}


@pytest.fixture
def store(tmp_path: Path) -> WeightStore:
    return WeightStore(tmp_path / "rho1.json")


@pytest.mark.parametrize("rho1", [0.0, 0.35, 0.7000000000000001, 1.05, 12.5, -0.25])
def test_saved_rho1_loads_back_exactly(store: WeightStore, rho1: float) -> None:
    store.save(rho1)
    assert store.load() == LoadResult(rho1, None, None)


def test_missing_file_loads_as_nothing_stored(store: WeightStore) -> None:
    assert store.load() == LoadResult(None, None, None)


def test_saved_file_is_self_describing_json(store: WeightStore) -> None:
    store.save(0.7)
    assert json.loads(store.path.read_text(encoding="utf-8")) == VALID_CONTENT


def test_save_replaces_the_previous_value(store: WeightStore) -> None:
    store.save(0.35)
    store.save(0.70)
    assert store.load().rho1 == 0.70
    assert files_in(store.path.parent) == {"rho1.json"}


def test_save_creates_missing_parent_directories(tmp_path: Path) -> None:
    store = WeightStore(tmp_path / "a" / "b" / "rho1.json")
    store.save(0.35)
    assert store.load().rho1 == 0.35


def test_path_accepts_a_string(tmp_path: Path) -> None:
    store = WeightStore(str(tmp_path / "rho1.json"))
    assert store.path == tmp_path / "rho1.json"


def test_empty_path_is_refused() -> None:
    with pytest.raises(ValueError, match="must not be empty"):
        WeightStore("")


@pytest.mark.parametrize("rho1", [math.nan, math.inf, -math.inf])
def test_non_finite_rho1_is_not_saved(store: WeightStore, rho1: float) -> None:
    store.save(0.35)
    with pytest.raises(ValueError, match="finite"):
        store.save(rho1)
    assert store.load().rho1 == 0.35


def test_save_syncs_the_data_then_the_rename_into_the_directory(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    # POSIX makes a rename durable only once its directory is synced (fsync(2)): the file's data
    # must reach the disk before the rename, and the directory after it, or a power cut can
    # bring back the old weight.
    events: list[tuple[str, object]] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(descriptor: int) -> None:
        status = os.fstat(descriptor)
        what = "directory" if stat.S_ISDIR(status.st_mode) else "file"
        events.append((what, (status.st_dev, status.st_ino)))
        real_fsync(descriptor)

    def replace(source: object, target: object) -> None:
        events.append(("replace", None))
        real_replace(source, target)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    store.save(0.35)
    monkeypatch.undo()
    folder = os.stat(store.path.parent)
    assert [what for what, _ in events] == ["file", "replace", "directory"]
    assert events[-1][1] == (folder.st_dev, folder.st_ino), "the folder of the weight file"
    saved = os.stat(store.path)
    assert events[0][1] == (saved.st_dev, saved.st_ino), "the data now under the file's name"


@pytest.mark.parametrize("failing_call", ["replace", "fsync"])
def test_failed_save_keeps_the_old_value_and_leaves_no_temporary_file(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch, failing_call: str
) -> None:
    store.save(0.35)

    def fail(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, failing_call, fail)
    with pytest.raises(OSError, match="No space left"):
        store.save(0.70)
    monkeypatch.undo()
    assert store.load() == LoadResult(0.35, None, None)
    assert files_in(store.path.parent) == {"rho1.json"}


def test_failed_write_keeps_the_old_value(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    store.save(0.35)
    original_fdopen = os.fdopen

    class FullDisk:
        def __init__(self, stream: object) -> None:
            self._stream = stream

        def __enter__(self) -> FullDisk:
            return self

        def __exit__(self, *exc_info: object) -> None:
            self._stream.close()  # type: ignore[attr-defined]

        def write(self, data: bytes) -> int:
            self._stream.write(data[: len(data) // 2])  # type: ignore[attr-defined]
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fdopen", lambda *a, **k: FullDisk(original_fdopen(*a, **k)))
    with pytest.raises(OSError):
        store.save(0.70)
    monkeypatch.undo()
    assert store.load().rho1 == 0.35
    assert files_in(store.path.parent) == {"rho1.json"}


def assert_reported_and_moved_aside(store: WeightStore, result: LoadResult, reason: str) -> None:
    assert result.rho1 is None
    assert result.problem is not None
    assert reason in result.problem
    assert str(store.path) in result.problem
    assert result.moved_to == store.path.with_name("rho1.json.corrupt")
    assert os.path.lexists(result.moved_to)
    assert not os.path.lexists(store.path)


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (json.dumps(VALID_CONTENT)[:20].encode(), "not valid JSON"),
        (b"", "not valid JSON"),
        (b"\x00\xff\xfe garbage \x80", "not UTF-8"),
        (b"rho1 = 0.7", "not valid JSON"),
        (b'{"format": "amos-ros rho1", "version": 1, "rho1": NaN}', "finite"),
        (b'{"format": "amos-ros rho1", "version": 1, "rho1": Infinity}', "finite"),
        (b'{"format": "amos-ros rho1", "version": 1, "rho1": 1e999}', "finite"),
        (b'{"format": "amos-ros rho1", "version": 1, "rho1": "0.7"}', "finite"),
        (b'{"format": "amos-ros rho1", "version": 1, "rho1": true}', "finite"),
        (b'{"format": "amos-ros rho1", "version": 1}', "no rho1"),
        (b'{"format": "amos-ros rho1", "version": 2, "rho1": 0.7}', "version"),
        (b'{"format": "something else", "version": 1, "rho1": 0.7}', "format"),
        (b"[0.7]", "JSON object"),
        (b"0.7", "JSON object"),
    ],
)
def test_bad_file_is_reported_and_moved_aside(
    store: WeightStore, content: bytes, reason: str
) -> None:
    store.path.write_bytes(content)
    result = store.load()
    assert_reported_and_moved_aside(store, result, reason)
    assert result.moved_to is not None
    assert result.moved_to.read_bytes() == content


def test_oversized_file_is_reported_and_moved_aside(store: WeightStore) -> None:
    store.path.write_bytes(b" " * 100_000 + json.dumps(VALID_CONTENT).encode())
    assert_reported_and_moved_aside(store, store.load(), "larger than")


def test_directory_in_place_of_the_file_is_reported_and_moved_aside(store: WeightStore) -> None:
    store.path.mkdir()
    (store.path / "inside.txt").write_text("kept")
    result = store.load()
    assert_reported_and_moved_aside(store, result, "directory")
    assert result.moved_to is not None
    assert (result.moved_to / "inside.txt").read_text() == "kept"


def test_unreadable_file_is_reported_and_moved_aside() -> None:
    # Run without root's privileges (tests/amos_testing.unprivileged): root reads any file.
    store = WeightStore(world_reachable_dir() / "rho1.json")
    store.save(0.7)
    store.path.chmod(0)
    store.path.parent.chmod(0o777)
    assert_reported_and_moved_aside(store, unprivileged(store.load), "unreadable")


def test_file_that_cannot_be_opened_is_reported_and_moved_aside(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    store.save(0.7)

    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied")

    # Works as root too, where chmod cannot make a file unreadable.
    monkeypatch.setattr(weight_store, "open", refuse, raising=False)
    result = store.load()
    monkeypatch.undo()
    assert_reported_and_moved_aside(store, result, "unreadable: Permission denied")


def test_earlier_corrupt_files_are_not_overwritten(store: WeightStore) -> None:
    store.path.with_name("rho1.json.corrupt").write_text("first")
    store.path.with_name("rho1.json.corrupt.1").write_text("second")
    store.path.write_text("third")
    result = store.load()
    assert result.moved_to == store.path.with_name("rho1.json.corrupt.2")
    assert store.path.with_name("rho1.json.corrupt").read_text() == "first"
    assert store.path.with_name("rho1.json.corrupt.1").read_text() == "second"
    assert result.moved_to.read_text() == "third"


def test_save_after_a_corrupt_file_works(store: WeightStore) -> None:
    store.path.write_text("garbage")
    store.load()
    store.save(0.35)
    assert store.load() == LoadResult(0.35, None, None)


def test_corrupt_file_that_cannot_be_moved_is_still_reported(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    store.path.write_text("garbage")

    def refuse(*args: object) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "rename", refuse)
    result = store.load()
    assert result.rho1 is None
    assert result.moved_to is None
    assert result.problem is not None
    assert result.problem.endswith("; could not move it aside: Permission denied")


def test_save_into_a_path_below_a_regular_file_raises_oserror(tmp_path: Path) -> None:
    blocker = tmp_path / "not_a_directory"
    blocker.write_text("a regular file")
    store = WeightStore(blocker / "rho1.json")
    with pytest.raises(OSError):
        store.save(0.35)
    assert blocker.read_text() == "a regular file"


def test_save_into_a_read_only_directory_raises_oserror() -> None:
    # Run without root's privileges (tests/amos_testing.unprivileged): root writes anywhere.
    directory = world_reachable_dir() / "read_only"
    directory.mkdir()
    store = WeightStore(directory / "rho1.json")
    directory.chmod(0o555)
    try:
        with pytest.raises(OSError):
            unprivileged(lambda: store.save(0.35))
        assert files_in(directory) == set()
    finally:
        directory.chmod(0o700)


def test_save_over_a_directory_raises_oserror_and_leaves_no_temporary_file(
    store: WeightStore,
) -> None:
    store.path.mkdir()
    with pytest.raises(OSError):
        store.save(0.35)
    assert files_in(store.path.parent) == {"rho1.json"}


def test_a_save_killed_before_its_rename_leaves_the_last_value_and_is_cleaned_up(
    store: WeightStore,
) -> None:
    """SIGKILL between the write of the temporary file and its rename: the file still holds the
    last value saved whole, the half-done one is not taken for it, and the next load removes
    the temporary (nothing else in the folder)."""
    store.save(0.35)
    stale = store.path.with_name(f".{store.path.name}.k1ll3d{weight_store.TEMPORARY_SUFFIX}")
    stale.write_text('{"format": "amos-ros rho1", "version": 1, "rho1": 0.7')  # cut short
    neighbour = store.path.with_name("notes.tmp")
    neighbour.write_text("someone else's")
    assert store.load() == LoadResult(0.35, None, None)
    assert not stale.exists()
    assert neighbour.read_text() == "someone else's"
    store.save(0.7)
    assert store.load() == LoadResult(0.7, None, None)


@pytest.mark.parametrize(
    ("namespace", "parts"),
    [("/amos", ("amos",)), ("/fleet/robot1", ("fleet", "robot1")), ("/", ()), ("amos", ("amos",))],
)
def test_a_bring_up_keeps_the_weight_under_ros_home_by_namespace(namespace, parts) -> None:
    path = weight_store.default_weight_file(namespace, {"ROS_HOME": "/r"})
    assert path == Path("/r", "amos", *parts, "rho1.json")


def test_without_ros_home_the_weight_is_kept_under_dot_ros_as_ros_keeps_its_logs() -> None:
    path = weight_store.default_weight_file("/amos", {})
    assert path == Path.home() / ".ros" / "amos" / "amos" / "rho1.json"


def test_a_namespace_cannot_lead_the_weight_file_out_of_ros_home() -> None:
    with pytest.raises(ValueError, match=r"\.\."):
        weight_store.default_weight_file("/amos/../..", {"ROS_HOME": "/r"})
