"""The one place for the graph's names, the tick rate and the layout of ``sim/scenario``.

Everything here is public interface (docs/interfaces.md): topic names are relative so that
``--ros-args -r __ns:=/other`` moves the whole graph.
"""

from __future__ import annotations

DEFAULT_NAMESPACE = "/amos"

#: One control tick = one AMOS PDA step.
TICK_RATE_HZ = 14.0

#: Seconds between two repeats of the same throttled warning of a node.
WARN_THROTTLE_S = 2.0

#: learning/v beyond +-V_LIMIT is refused as garbage by its subscriber (cpg_node); the learner's
#: parameter ranges keep every v it can compute well inside it.
V_LIMIT = 10.0


class Topics:
    """Relative topic names of the node graph."""

    AW = "sensors/aw"
    IR7 = "sensors/ir7"
    SENSORS_RAW = "sensors/raw"
    CS = "preprocess/cs"
    US = "preprocess/us"
    OBSTACLE_LEFT = "preprocess/obstacle_left"
    OBSTACLE_RIGHT = "preprocess/obstacle_right"
    RHO1 = "learning/rho1"
    V = "learning/v"
    JOINT_COMMANDS = "joint_commands"
    JOINT_STATES = "joint_states"
    ODOM = "sim/odom"
    PREDATOR_DISTANCE = "sim/predator_distance"
    OBSTACLE_DISTANCE = "sim/obstacle_distance"
    SCENARIO = "sim/scenario"
    CLOCK = "/clock"
    #: The predator as a visualization_msgs/Marker in the odom frame.
    PREDATOR_MARKER = "sim/predator_marker"
    #: Standard absolute names: diagnostics (diagnostic_msgs/DiagnosticArray), TF, and the
    #: robot description (std_msgs/String, latched) that the recording carries.
    DIAGNOSTICS = "/diagnostics"
    TF = "/tf"
    TF_STATIC = "/tf_static"
    ROBOT_DESCRIPTION = "/robot_description"


class Frames:
    """Coordinate frames (REP 105): odometry is ``odom`` -> ``base_link``, the URDF's root."""

    ODOM = "odom"
    BASE = "base_link"


class NodeNames:
    PREPROCESS = "preprocess_node"
    ICO = "ico_node"
    CPG = "cpg_node"
    SIM_BRIDGE = "sim_bridge_node"
    RECORDER = "recorder_node"


#: Fields of ``sim/scenario`` (std_msgs/Float32MultiArray), in order. ``protocol`` and
#: ``ended_by`` carry indices into SCENARIO_PROTOCOLS and ATTACK_ENDINGS; ``approach_speed``
#: is the current attack's approach speed in m/s.
SCENARIO_FIELDS = (
    "attack",
    "phase",
    "sound_on",
    "tone_hz",
    "finished",
    "protocol",
    "ended_by",
    "approach_speed",
)
#: Phases of the predator scenario: ``sim/scenario`` carries the index into this tuple
#: (``lead``: the speaker sounds at its start point before it moves; appended, so that the
#: older codes keep their values).
SCENARIO_PHASES = ("waiting", "approach", "retreat", "pause", "finished", "lead")
#: Conditioning protocols of the predator scenario (docs/science.md; sim_bridge_node
#: parameter ``scenario.protocol``).
SCENARIO_PROTOCOLS = (
    "delay",
    "trace",
    "backward",
    "unpaired",
    "cs_only",
    "us_only",
    "other_tone",
)
#: Why the current or last attack ended (none: it has not ended yet; outrun and caught under the
#: pursuit rule, gave_up under give_up; timeout: give_up's max_attack_s, or pursuit's catch after
#: its timeout).
ATTACK_ENDINGS = ("none", "outrun", "caught", "gave_up", "timeout")
