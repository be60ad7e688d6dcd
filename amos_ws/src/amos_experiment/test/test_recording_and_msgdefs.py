import math
from pathlib import Path

import pytest
from amos_experiment.msgdefs import ros2msg_definition
from amos_experiment.recording import COLUMNS, TickTable, read_csv


def test_table_closes_one_row_per_tick_with_the_newest_values(tmp_path: Path) -> None:
    table = TickTable()
    table.start_tick(0.0)
    table.update(rho1=0.0, v=0.1)
    table.update(v=0.2)
    table.start_tick(1 / 14)
    table.update(rho1=0.35)
    table.close_tick()
    assert [row["v"] for row in table.rows] == [0.2, 0.2]
    assert [row["rho1"] for row in table.rows] == [0.0, 0.35]
    table.write_csv(tmp_path / "t.csv")
    columns = read_csv(tmp_path / "t.csv")
    assert list(columns) == list(COLUMNS)
    assert columns["rho1"] == [0.0, 0.35]
    assert math.isnan(columns["aw_raw"][0])


def test_unknown_column_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown column"):
        TickTable().update(speed=1.0)


def test_ros2msg_definition_includes_every_dependency_once() -> None:
    text = ros2msg_definition("nav_msgs/msg/Odometry")
    for dependency in (
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
    ):
        assert text.count(f"MSG: {dependency}\n") == 1, dependency


def test_ros2msg_definition_decodes_with_mcap_ros2() -> None:
    from mcap_ros2._dynamic import generate_dynamic

    decoders = generate_dynamic(
        "sensor_msgs/msg/JointState", ros2msg_definition("sensor_msgs/msg/JointState")
    )
    assert "sensor_msgs/msg/JointState" in decoders
