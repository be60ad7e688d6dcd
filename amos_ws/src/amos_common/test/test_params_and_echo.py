import math

from amos_common.echo import to_csv, to_yaml
from amos_common.ros import ParamSpec
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32


def test_param_spec_refuses_values_outside_its_range_with_a_reason() -> None:
    spec = ParamSpec("mu", 0.35, "learning rate", minimum=0.0)
    assert spec.check(0.5) is None
    assert "must be >= 0.0" in spec.check(-0.1)
    assert "finite" in spec.check(math.nan)
    assert "must be a float" in spec.check("fast")


def test_param_spec_accepts_integers_for_floats_but_not_bools_for_ints() -> None:
    assert ParamSpec("rate_hz", 14.0, "rate", minimum=0.5).check(14) is None
    assert ParamSpec("seed", 0, "seed").check(True) is not None


def test_param_spec_choices_and_unset_nan() -> None:
    profile = ParamSpec("profile", "escape", "p", choices=("escape", "paper"))
    assert profile.check("paper") is None
    assert "one of" in profile.check("fast")
    override = ParamSpec(
        "i1", math.nan, "override", minimum=-1.0, maximum=1.0, nan_means_unset=True
    )
    assert override.check(math.nan) is None
    assert override.check(2.0) is not None


def test_descriptor_carries_range_and_read_only_flag() -> None:
    descriptor = ParamSpec("rate_hz", 14.0, "rate", "Hz", minimum=0.5, read_only=True).descriptor()
    assert descriptor.read_only
    assert descriptor.floating_point_range[0].from_value == 0.5
    assert "[Hz]" in descriptor.description


def test_echo_prints_like_ros2_topic_echo() -> None:
    assert to_yaml(Float32(data=0.5)) == "data: 0.5"
    state = JointState(name=["TR1", "BJ"], position=[0.25, -0.5])
    text = to_yaml(state)
    assert "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''" in text
    assert "name:\n- TR1\n- BJ" in text
    assert "position:\n- 0.25\n- -0.5" in text
    assert "velocity: []" in text
    assert to_csv(state) == "0,0,,TR1,BJ,0.25,-0.5"
