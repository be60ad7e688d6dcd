import math
from pathlib import Path

import pytest
from amos_common.qos import LATCHED_QOS, TICK_QOS
from amos_description.frames import Transform
from amos_description.tf_message import tf_message
from amos_recorder.bag import BagWriter
from amos_recorder.recording import COLUMNS, TickTable, read_csv
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float32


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


TICK = 1 / 14


def test_a_ticks_answer_goes_to_its_row_however_late_and_only_its_first() -> None:
    """m_tc is the command stamped with the row's tick: a late one lands in its own row, the
    open row repeats it while it has no answer of its own, and a second, stale or unstamped
    command (stamp 0: the first tick's time) changes nothing (docs/interfaces.md, Timing)."""
    table = TickTable()
    table.start_tick(0.0)
    assert table.answer(0.0, m_tc=0.1)
    table.start_tick(TICK)
    table.start_tick(2 * TICK)  # tick 1's answer is late: it comes in tick 2
    assert table.answer(TICK, m_tc=0.2)
    assert not table.answer(TICK, m_tc=9.0)  # a second answer to tick 1
    assert not table.answer(0.0, m_tc=9.0)  # unstamped, or stale: tick 0 has its answer
    assert not table.answer(5 * TICK, m_tc=9.0)  # a tick that has not begun
    table.start_tick(3 * TICK)
    assert table.answer(3 * TICK, m_tc=0.4)  # tick 2 gets none
    table.close_tick()
    assert [row["m_tc"] for row in table.rows] == [0.1, 0.2, 0.2, 0.4]


def test_unknown_column_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown column"):
        TickTable().update(speed=1.0)


def test_bag_holds_received_messages_with_their_qos(tmp_path: Path) -> None:
    """A rosbag2 bag read back with rosbags' own reader: metadata, QoS, the messages."""
    bag = BagWriter(tmp_path / "bag")
    bag.add_topic("/amos/learning/rho1", "std_msgs/msg/Float32", LATCHED_QOS)
    bag.add_topic("/tf", "tf2_msgs/msg/TFMessage", TICK_QOS)
    bag.write("/amos/learning/rho1", 5, serialize_message(Float32(data=0.35)))
    tf = Transform("odom", "base_link", (1.0, 2.0, 0.125), (0.0, 0.0, 0.6, 0.8))
    bag.write("/tf", 7, serialize_message(tf_message([tf], Time(sec=7, nanosec=123))))
    bag.close()
    assert (tmp_path / "bag" / "metadata.yaml").is_file()
    assert len(list((tmp_path / "bag").glob("*.mcap"))) == 1
    with AnyReader([tmp_path / "bag"]) as reader:
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        messages = {
            c.topic: (t, reader.deserialize(data, c.msgtype)) for c, t, data in reader.messages()
        }
    assert qos["/amos/learning/rho1"][0].durability.name == "TRANSIENT_LOCAL"
    assert qos["/amos/learning/rho1"][0].depth == 1
    assert qos["/tf"][0].durability.name == "VOLATILE"
    stamp, rho1 = messages["/amos/learning/rho1"]
    assert stamp == 5 and rho1.data == pytest.approx(0.35)  # float32 of 0.35
    stamp, received = messages["/tf"]
    (stamped,) = received.transforms
    assert stamp == 7
    assert (stamped.header.stamp.sec, stamped.header.stamp.nanosec) == (7, 123)
    assert (stamped.header.frame_id, stamped.child_frame_id) == ("odom", "base_link")
    assert stamped.transform.translation.z == 0.125
    assert stamped.transform.rotation.w == 0.8
