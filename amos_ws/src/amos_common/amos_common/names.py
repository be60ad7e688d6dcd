"""The one place for the graph's names, the tick rate and the sensor layout.

Everything here is public interface (see the README's interface section): topic names are
relative so that ``--ros-args -r __ns:=/other`` moves the whole graph.
"""

from __future__ import annotations

DEFAULT_NAMESPACE = "/amos"

#: One control tick = one AMOS PDA step.
TICK_RATE_HZ = 14.0


class Topics:
    """Relative topic names of the node graph."""

    AW = "sensors/aw"
    IR7 = "sensors/ir7"
    SENSORS_RAW = "sensors/raw"
    CS = "preprocess/cs"
    US = "preprocess/us"
    RHO1 = "learning/rho1"
    V = "learning/v"
    JOINT_COMMANDS = "joint_commands"
    JOINT_STATES = "joint_states"
    ODOM = "sim/odom"
    PREDATOR_DISTANCE = "sim/predator_distance"
    SCENARIO = "sim/scenario"
    CLOCK = "/clock"


class NodeNames:
    PREPROCESS = "preprocess_node"
    ICO = "ico_node"
    CPG = "cpg_node"
    SIM_BRIDGE = "sim_bridge_node"
    RECORDER = "recorder_node"


SIDES = ("R", "L")
LEG_INDICES = (1, 2, 3)  # 1 front, 2 middle, 3 hind
JOINT_KINDS = ("T", "C", "F")  # TC, CTr, FTi

#: The 18 leg servos, in the order of the interface: TR1 TR2 TR3 CR1 ... FL3.
LEG_JOINT_NAMES: tuple[str, ...] = tuple(
    f"{kind}{side}{leg}" for side in SIDES for kind in JOINT_KINDS for leg in LEG_INDICES
)
BACKBONE_JOINT = "BJ"
TAIL_JOINT = "TAIL"
#: Every commanded joint: 18 leg servos, the backbone joint and the tail.
JOINT_NAMES: tuple[str, ...] = (*LEG_JOINT_NAMES, BACKBONE_JOINT, TAIL_JOINT)

#: Legs of each tripod; the two tripods move in anti-phase.
TRIPOD_A = ("R1", "L2", "R3")
TRIPOD_B = ("L1", "R2", "L3")

#: The 20 AMOS sensors, in the order of ``sensors/raw``.
SENSOR_LABELS: tuple[str, ...] = (
    "FC1",
    "FC2",
    "FC3",
    "FC4",
    "FC5",
    "FC6",
    "IR1",
    "IR2",
    "IR3",
    "IR4",
    "IR5",
    "IR6",
    "IR7",
    "LDR1",
    "LDR2",
    "GR",
    "IM",
    "UD",
    "I",
    "AW",
)

#: Fields of ``sim/scenario`` (std_msgs/Float32MultiArray), in order.
SCENARIO_FIELDS = ("attack", "phase", "sound_on", "tone_hz", "finished")
#: Phase codes of the predator scenario: ``sim/scenario`` carries the index into this tuple.
SCENARIO_PHASES = ("waiting", "approach", "retreat", "pause", "finished")
