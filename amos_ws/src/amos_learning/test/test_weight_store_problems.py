"""What the weight store reports for each kind of bad file (amos_learning.weight_store): the
message survivors of scripts/mutate.sh weight_store (docs/testing.md). The expected texts are
the ones the module writes; the size limit is MAX_FILE_BYTES inclusive."""

from __future__ import annotations

import json
import math

import pytest
from amos_learning.weight_store import FORMAT_TAG, MAX_FILE_BYTES, WeightStore

GOOD = {"format": FORMAT_TAG, "version": 1, "rho1": 0.5}


def _problem(tmp_path, data: bytes) -> str:
    path = tmp_path / "rho1.json"
    path.write_bytes(data)
    result = WeightStore(path).load()
    assert result.rho1 is None
    return result.problem


@pytest.mark.parametrize(
    ("data", "ending"),
    [
        (b"[1]", "expected a JSON object, found list"),
        (json.dumps({**GOOD, "format": "x"}).encode(), "format is 'x', expected 'amos-ros rho1'"),
        (json.dumps({"format": FORMAT_TAG, "version": 1}).encode(), "no rho1 in the file"),
        (
            b'{"format": "amos-ros rho1", "version": 1, "rho1": NaN}',
            "rho1 must be a finite number, the file holds NaN",
        ),
        (b"\xff\xfe", "not UTF-8 text"),
    ],
)
def test_a_bad_file_is_reported_with_what_is_wrong(tmp_path, data: bytes, ending: str) -> None:
    assert _problem(tmp_path, data).endswith(f"is corrupt: {ending}")


def test_a_directory_in_the_place_of_the_file_is_reported_as_such(tmp_path) -> None:
    (tmp_path / "rho1.json").mkdir()
    problem = WeightStore(tmp_path / "rho1.json").load().problem
    assert problem.endswith("is corrupt: a directory is in the place of the file")


def test_a_file_of_exactly_max_file_bytes_is_read(tmp_path) -> None:
    text = json.dumps(GOOD)
    path = tmp_path / "rho1.json"
    path.write_bytes(text.encode().ljust(MAX_FILE_BYTES))  # JSON allows trailing whitespace
    assert path.stat().st_size == MAX_FILE_BYTES
    assert WeightStore(path).load().rho1 == 0.5


def test_saving_a_non_finite_rho1_is_refused_by_name(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"^rho1 must be a finite number, got nan$"):
        WeightStore(tmp_path / "rho1.json").save(math.nan)


def test_an_empty_path_is_refused_as_such() -> None:
    with pytest.raises(ValueError, match=r"^the weight file path must not be empty$"):
        WeightStore("")
