"""Where the weight store puts its files and what it does when the file system says no
(amos_learning.weight_store): the survivors of scripts/mutate.sh weight_store that are not
equivalent (docs/testing.md). The expected names come from the module's docstring
(``<name>.corrupt``, ``<name>.corrupt.1``, ...), its stale-temporary pattern
(``.<name>.*.tmp``, the one ``load`` removes) and POSIX (a rename is atomic within one
directory; fsync of a directory opened with O_DIRECTORY, read-only)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from amos_learning import weight_store
from amos_learning.weight_store import LoadResult, WeightStore


@pytest.fixture
def store(tmp_path: Path) -> WeightStore:
    return WeightStore(tmp_path / "rho1.json")


def test_the_temporary_of_a_save_is_one_the_next_load_cleans_up(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The temporary is written in the file's own directory (so that the rename is atomic and
    never crosses file systems) under a name that load's clean-up knows: a copy of it left at
    that name, as a save killed before its rename leaves it, is removed by the next load."""
    sources: list[Path] = []
    real_replace = os.replace

    def replace(source: str, target: object) -> None:
        sources.append(Path(source))
        real_replace(source, target)

    monkeypatch.setattr(os, "replace", replace)
    store.save(0.35)
    monkeypatch.undo()
    [temporary] = sources
    assert temporary.parent == store.path.parent
    temporary.write_text('{"format": "amos-ros rho1", "version": 1, "rho1": 0.7')  # cut short
    assert store.load() == LoadResult(0.35, None, None)
    assert not temporary.exists()


def test_the_directory_is_synced_through_a_read_only_directory_descriptor(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    """open(2) with O_DIRECTORY fails unless the path is a directory, and a directory can only
    be opened read-only: the flags the directory sync opens the folder with."""
    opened: list[tuple[Path, int]] = []
    real_open = os.open

    def spy(path: object, flags: int, *args: object, **kwargs: object) -> int:
        opened.append((Path(os.fspath(path)), flags))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", spy)
    store.save(0.35)
    monkeypatch.undo()
    [flags] = [flags for path, flags in opened if path == store.path.parent]
    assert flags & os.O_DIRECTORY
    assert flags & os.O_ACCMODE == os.O_RDONLY


def test_a_failed_save_whose_temporary_cannot_be_removed_raises_the_first_error(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The caller learns why the save failed (the disk is full), not that the clean-up after
    it failed too."""

    def full(*args: object) -> None:
        raise OSError(28, "No space left on device")

    def refuse(*args: object) -> None:
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "replace", full)
    monkeypatch.setattr(os, "unlink", refuse)
    with pytest.raises(OSError, match="No space left on device"):
        store.save(0.35)


def test_a_stale_temporary_that_cannot_be_removed_does_not_stop_the_load(
    store: WeightStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    store.save(0.35)
    stale = store.path.with_name(f".{store.path.name}.k1ll3d{weight_store.TEMPORARY_SUFFIX}")
    stale.write_text("half")

    def refuse(self: Path, *args: object, **kwargs: object) -> None:
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(Path, "unlink", refuse)
    assert store.load() == LoadResult(0.35, None, None)
    monkeypatch.undo()
    assert stale.read_text() == "half"


def test_the_first_file_moved_aside_after_corrupt_is_corrupt_1(store: WeightStore) -> None:
    store.path.with_name("rho1.json.corrupt").write_text("first")
    store.path.write_text("second")
    assert store.load().moved_to == store.path.with_name("rho1.json.corrupt.1")


def test_without_an_environment_given_the_process_environment_is_used(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    assert weight_store.default_weight_file("/amos") == tmp_path / "amos" / "amos" / "rho1.json"


def test_a_namespace_with_a_dot_part_is_refused() -> None:
    with pytest.raises(ValueError, match=r"no \. or \.\. parts, got '/amos/\./x'"):
        weight_store.default_weight_file("/amos/./x", {"ROS_HOME": "/r"})
