"""The one place for the graph's names, the tick rate and the layout of ``sim/scenario``.

Everything here is public interface (docs/interfaces.md): topic names are relative so that
``--ros-args -r __ns:=/other`` moves the whole graph.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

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
    #: The robot description (std_msgs/String, latched), relative as robot_state_publisher's.
    ROBOT_DESCRIPTION = "robot_description"
    #: Standard absolute names: diagnostics (diagnostic_msgs/DiagnosticArray) and TF (several
    #: robots share them; their frames carry a prefix, see :func:`frame_prefix`).
    DIAGNOSTICS = "/diagnostics"
    TF = "/tf"
    TF_STATIC = "/tf_static"


class Frames:
    """Coordinate frames (REP 105): odometry is ``odom`` -> ``base_link``, the URDF's root."""

    ODOM = "odom"
    BASE = "base_link"


def frame_prefix(namespace: str) -> str:
    """The prefix of every TF frame of the graph in ``namespace``, as robot_state_publisher's
    ``frame_prefix`` puts it before each link: none for the default namespace (one robot keeps
    the plain REP 105 names), ``<namespace>/`` for any other (``/fleet/robot1`` gives
    ``fleet/robot1/``), so that robots side by side share /tf without sharing a frame."""
    parts = [p for p in namespace.split("/") if p]
    if not parts or "/" + "/".join(parts) == DEFAULT_NAMESPACE:
        return ""
    return "/".join(parts) + "/"


class NodeNames:
    PREPROCESS = "preprocess_node"
    ICO = "ico_node"
    CPG = "cpg_node"
    SIM_BRIDGE = "sim_bridge_node"
    #: robot_state_publisher's three topics from the description (amos_description).
    STATE_PUBLISHER = "state_publisher"
    #: The real robot's bridge (amos_hardware), in the simulator's place.
    HARDWARE_BRIDGE = "hardware_bridge_node"
    RECORDER = "recorder_node"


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


class Scenario(NamedTuple):
    """One ``sim/scenario`` message (std_msgs/Float32MultiArray), its fields in order, each as
    sent: ``phase``, ``protocol`` and ``ended_by`` carry indices into SCENARIO_PHASES,
    SCENARIO_PROTOCOLS and ATTACK_ENDINGS; ``sound_on`` and ``finished`` are 0/1;
    ``approach_speed`` is the current attack's approach speed in m/s. Fields are only ever
    appended, so that a reader keeps working with a newer writer."""

    attack: float
    phase: float
    sound_on: float
    tone_hz: float
    finished: float
    protocol: float
    ended_by: float
    approach_speed: float

    @property
    def phase_name(self) -> str:
        """The phase as a word of SCENARIO_PHASES."""
        return SCENARIO_PHASES[int(self.phase)]

    @property
    def is_finished(self) -> bool:
        """The scenario is over (its last attack has ended)."""
        return self.finished > 0.5


#: Fields of ``sim/scenario``, in order (the layout: see :class:`Scenario`).
SCENARIO_FIELDS: tuple[str, ...] = Scenario._fields
#: The label of the message's one dimension: the fields and the words behind each code.
SCENARIO_LABEL = (
    "scenario:"
    + " ".join(SCENARIO_FIELDS)
    + " phases:"
    + ",".join(SCENARIO_PHASES)
    + " protocols:"
    + ",".join(SCENARIO_PROTOCOLS)
    + " endings:"
    + ",".join(ATTACK_ENDINGS)
)


def encode_scenario(
    *,
    attack: int,
    phase: str,
    sound_on: bool,
    tone_hz: float,
    finished: bool,
    protocol: str,
    ended_by: str,
    approach_speed: float,
) -> list[float]:
    """The data of one ``sim/scenario`` message; the words become their codes."""
    scenario = Scenario(
        attack=float(attack),
        phase=float(SCENARIO_PHASES.index(phase)),
        sound_on=float(sound_on),
        tone_hz=float(tone_hz),
        finished=float(finished),
        protocol=float(SCENARIO_PROTOCOLS.index(protocol)),
        ended_by=float(ATTACK_ENDINGS.index(ended_by)),
        approach_speed=float(approach_speed),
    )
    return list(scenario)


def decode_scenario(data: Sequence[float]) -> Scenario:
    """One ``sim/scenario`` message's data as a :class:`Scenario`; values past the known fields
    (a newer writer's) are ignored. Raises ValueError when fields are missing."""
    if len(data) < len(SCENARIO_FIELDS):
        raise ValueError(
            f"sim/scenario carries {len(data)} values, expected {len(SCENARIO_FIELDS)} "
            f"({' '.join(SCENARIO_FIELDS)})"
        )
    return Scenario(*(float(value) for value in data[: len(SCENARIO_FIELDS)]))
