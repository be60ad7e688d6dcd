"""The TF frame prefix of a graph by its namespace (as robot_state_publisher's frame_prefix)."""

from __future__ import annotations

import pytest
from amos_common.names import DEFAULT_NAMESPACE, frame_prefix


@pytest.mark.parametrize(
    ("namespace", "prefix"),
    [
        # The default graph keeps REP 105's plain names, with or without slashes around it.
        (DEFAULT_NAMESPACE, ""),
        ("amos", ""),
        ("/amos/", ""),
        ("", ""),
        ("/", ""),
        # Any other namespace, nested ones too, prefixes every frame with itself and a slash.
        ("rb", "rb/"),
        ("/rb", "rb/"),
        ("/fleet/robot1", "fleet/robot1/"),
        ("fleet//robot1/", "fleet/robot1/"),
        # Only the whole default namespace is the default: nested under it is another graph.
        ("/amos/robot2", "amos/robot2/"),
        ("/amosx", "amosx/"),
    ],
)
def test_the_frame_prefix_is_the_namespace_except_for_the_default_one(namespace, prefix) -> None:
    assert frame_prefix(namespace) == prefix
