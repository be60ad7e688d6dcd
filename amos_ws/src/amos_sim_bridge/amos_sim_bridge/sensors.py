"""The 20 AMOS sensors: mounts, ranges and the mappings from simulated quantities to readings.

Pure numpy mappings, the ray-cast helper, and :class:`SensorSuite`, which samples all 20 from a
PyBullet client once per tick. The order of every reading vector is
``amos_common.robot.SENSOR_LABELS``:

==========  =========================================================================
FC1..FC6    foot contact of R1 R2 R3 L1 L2 L3: normal force / ``fc_full_scale_n``, 0..1
IR1..IR6    infrared ray casts, front-right, front-left, right and left of the front
            part, right and left of the rear part; IR7 straight back from the tail tip.
            reading = 1 - d / range (0 nothing in range, 1 touching)
LDR1, LDR2  light at the front (right, left), from the lamp: inverse-square-ish, 0..1
GR          yaw rate of the front body part, rad/s, body frame (positive = turning left)
IM          pitch of the front body part, rad, positive = nose up
UD          upside-down detector: 1 when the body's up axis points below the horizon
I           motor current, A: ``current_per_torque_a_nm`` * sum |applied servo torque|
AW          auditory-wind: band-pass response to the sound sources, 0..1 (see aw_response)
==========  =========================================================================
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from amos_common.robot import LEGS, SENSOR_INDEX, SENSOR_LABELS
from amos_description.geometry import rotation_matrix
from amos_description.robot_model import BASE_LINK, REAR_LINK, TAIL_TIP_LINK
from amos_description.robot_table import ROBOT

#: Collision-filter group bit of every robot link; the sensor rays ignore it (no self-hits).
ROBOT_COLLISION_GROUP = 0x4
RAY_COLLISION_MASK = 0xFFFF & ~ROBOT_COLLISION_GROUP
#: Sensors sit this far outside the surface of the part carrying them.
MOUNT_CLEARANCE_M = 0.002


@dataclass(frozen=True)
class RayMount:
    """An infrared sensor: the link carrying it, position and unit direction in that link's
    frame, and its range (m)."""

    label: str
    link: str
    position: tuple[float, float, float]
    direction: tuple[float, float, float]
    range_m: float


def _heading(yaw_deg: float) -> tuple[float, float, float]:
    yaw = math.radians(yaw_deg)
    return (math.cos(yaw), math.sin(yaw), 0.0)


#: Front infrared range (m) of IR1, IR2; side IR3..IR6; rear IR7 (the predator sensor).
FRONT_IR_RANGE_M = 0.40
SIDE_IR_RANGE_M = 0.30
REAR_IR_RANGE_M = 0.35
#: The front IRs look this far (deg) to their side of straight ahead.
FRONT_IR_SPLAY_DEG = 20.0
#: The side IRs of the front part sit this far ahead of the front legs (m) and look this far
#: (deg) out from straight ahead: across the path of the front feet, which the front IRs miss.
FRONT_SIDE_IR_X_M = 0.035
FRONT_SIDE_IR_YAW_DEG = 55.0
#: The side IRs of the rear part sit this far behind the backbone joint (m).
REAR_SIDE_IR_X_M = -0.17


def ray_mounts() -> tuple[RayMount, ...]:
    """IR1..IR7 mounts for the robot table :data:`ROBOT`."""
    front_face = ROBOT.front_length_m / 2 + MOUNT_CLEARANCE_M
    side = ROBOT.body_width_m / 2 + MOUNT_CLEARANCE_M
    inner = ROBOT.body_width_m / 4
    tip = ROBOT.tail_tip_size_m / 2 + MOUNT_CLEARANCE_M
    splay = FRONT_IR_SPLAY_DEG
    return (
        RayMount("IR1", BASE_LINK, (front_face, -inner, 0.0), _heading(-splay), FRONT_IR_RANGE_M),
        RayMount("IR2", BASE_LINK, (front_face, inner, 0.0), _heading(splay), FRONT_IR_RANGE_M),
        RayMount(
            "IR3",
            BASE_LINK,
            (FRONT_SIDE_IR_X_M, -side, 0.0),
            _heading(-FRONT_SIDE_IR_YAW_DEG),
            FRONT_IR_RANGE_M,
        ),
        RayMount(
            "IR4",
            BASE_LINK,
            (FRONT_SIDE_IR_X_M, side, 0.0),
            _heading(FRONT_SIDE_IR_YAW_DEG),
            FRONT_IR_RANGE_M,
        ),
        RayMount(
            "IR5", REAR_LINK, (REAR_SIDE_IR_X_M, -side, 0.0), (0.0, -1.0, 0.0), SIDE_IR_RANGE_M
        ),
        RayMount("IR6", REAR_LINK, (REAR_SIDE_IR_X_M, side, 0.0), (0.0, 1.0, 0.0), SIDE_IR_RANGE_M),
        RayMount("IR7", TAIL_TIP_LINK, (-tip, 0.0, 0.0), (-1.0, 0.0, 0.0), REAR_IR_RANGE_M),
    )


@dataclass(frozen=True)
class LightMount:
    label: str
    position: tuple[float, float, float]
    direction: tuple[float, float, float]


#: The light sensors look this far (deg) to their side; both sit on the front part's top.
LDR_SPLAY_DEG = 30.0


def light_mounts() -> tuple[LightMount, ...]:
    x = ROBOT.front_length_m / 2
    y = ROBOT.body_width_m / 4
    z = ROBOT.body_height_m / 2 + MOUNT_CLEARANCE_M
    return (
        LightMount("LDR1", (x, -y, z), _heading(-LDR_SPLAY_DEG)),
        LightMount("LDR2", (x, y, z), _heading(LDR_SPLAY_DEG)),
    )


@dataclass
class SensorReading:
    """One tick's sensor sample: ``values`` in ``SENSOR_LABELS`` order; ``aw`` and ``ir7``
    are the same numbers as ``values`` at AW and IR7, for the two raw topics."""

    values: np.ndarray
    aw: float
    ir7: float
    time: float = 0.0

    def __getitem__(self, label: str) -> float:
        if label not in SENSOR_INDEX:
            raise KeyError(f"unknown sensor {label!r}; expected one of {', '.join(SENSOR_LABELS)}")
        return float(self.values[SENSOR_INDEX[label]])


@dataclass(frozen=True)
class SoundSource:
    """A tone at a world position, with a level (1 = the predator's speaker)."""

    position: np.ndarray
    frequency_hz: float
    level: float = 1.0


# --- mappings --------------------------------------------------------------------------------


def ir_reading(distance_m: np.ndarray | float, range_m: np.ndarray | float) -> np.ndarray:
    """1 - d/range clipped to [0, 1]: 0 nothing in range, 1 touching."""
    return np.clip(1.0 - np.asarray(distance_m, dtype=float) / range_m, 0.0, 1.0)


def aw_band_gain(frequency_hz: float, centre_hz: float, bandwidth_octaves: float) -> float:
    """Gaussian band-pass in log2 frequency: 1 at ``centre_hz``, exp(-1/2) one bandwidth away."""
    if frequency_hz <= 0:
        return 0.0
    octaves = math.log2(frequency_hz / centre_hz)
    return math.exp(-0.5 * (octaves / bandwidth_octaves) ** 2)


def aw_distance_gain(distance_m: float, distance_scale_m: float) -> float:
    """1 / (1 + (d/d0)^2): 1 at the source, 1/2 at ``distance_scale_m``."""
    return 1.0 / (1.0 + (distance_m / distance_scale_m) ** 2)


def aw_response(
    sensor_position: np.ndarray,
    sources: Sequence[SoundSource],
    centre_hz: float,
    bandwidth_octaves: float,
    distance_scale_m: float,
    noise: float = 0.0,
) -> float:
    """The auditory-wind reading: sum over sources of level * band gain * distance gain, plus
    ``noise`` (one Gaussian sample, drawn by the caller), clipped to [0, 1]."""
    total = noise
    for source in sources:
        distance = float(np.linalg.norm(np.asarray(source.position) - sensor_position))
        total += (
            source.level
            * aw_band_gain(source.frequency_hz, centre_hz, bandwidth_octaves)
            * aw_distance_gain(distance, distance_scale_m)
        )
    return float(min(1.0, max(0.0, total)))


def ldr_reading(
    sensor_position: np.ndarray,
    sensor_direction: np.ndarray,
    lamp_position: np.ndarray,
    intensity: float,
    distance_scale_m: float,
) -> float:
    """Light: intensity / (1 + (d/d0)^2) times a broad cosine lobe (1 facing the lamp, 0 facing
    away), clipped to [0, 1]."""
    offset = lamp_position - sensor_position
    distance = float(np.linalg.norm(offset))
    if distance == 0:
        return float(min(1.0, max(0.0, intensity)))
    facing = float(np.dot(offset / distance, sensor_direction))
    lobe = 0.5 * (1.0 + facing)
    value = intensity * lobe / (1.0 + (distance / distance_scale_m) ** 2)
    return float(min(1.0, max(0.0, value)))


@dataclass(frozen=True)
class BodyState:
    """What the sensors need of the robot at the end of a tick (world frame)."""

    base_position: np.ndarray
    base_rotation: np.ndarray
    angular_velocity: np.ndarray
    #: Applied servo torques (N m), ``JOINT_NAMES`` order.
    joint_effort: np.ndarray
    tail_tip: np.ndarray


@dataclass
class RayCaster:
    """Casts the seven IR rays in one batch (and, for the rays that found nothing, a second
    batch backwards to detect a start inside an object)."""

    client: Any
    ranges: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def distances(self, starts: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Distance to the first non-robot surface along each ray; ``range`` when none; 0 when
        the ray starts inside an object."""
        ends = starts + directions * self.ranges[:, None]
        hits = self.client.rayTestBatch(
            starts.tolist(), ends.tolist(), collisionFilterMask=RAY_COLLISION_MASK
        )
        fractions = np.array([hit[2] if hit[0] >= 0 else 1.0 for hit in hits])
        missed = [i for i, hit in enumerate(hits) if hit[0] < 0]
        if missed:
            back = self.client.rayTestBatch(
                ends[missed].tolist(),
                starts[missed].tolist(),
                collisionFilterMask=RAY_COLLISION_MASK,
            )
            for i, hit in zip(missed, back):
                # Nothing forward, but a surface crossed backwards: the start is inside it.
                if hit[0] >= 0:
                    fractions[i] = 0.0
        return fractions * self.ranges


class SensorSuite:
    """The 20 sensors of one robot in one PyBullet client, read once per tick.

    ``config`` is the simulation's ``SimConfig`` (its sensor fields); ``links`` maps link names
    to PyBullet link indices (the base link -1); ``feet`` are the foot link indices in ``LEGS``
    order; ``rng`` draws the sensor noise (one draw of IR + AW samples per reading).
    """

    def __init__(
        self,
        client: Any,
        robot: int,
        links: dict[str, int],
        feet: Sequence[int],
        config: Any,
        rng: np.random.Generator,
    ) -> None:
        self._client = client
        self._robot = robot
        self._config = config
        self._rng = rng
        self._foot_slot = {link: i for i, link in enumerate(feet)}
        self._mounts = ray_mounts()
        self._rays = RayCaster(client, np.array([m.range_m for m in self._mounts]))
        self._mount_links = [links[m.link] for m in self._mounts]
        self._lights = light_mounts()
        self._lamp = np.asarray(config.lamp_position, dtype=float)

    def foot_contact_forces(self) -> np.ndarray:
        """Normal contact force (N) on each foot (R1 R2 R3 L1 L2 L3), last physics step."""
        forces = np.zeros(len(LEGS))
        for contact in self._client.getContactPoints(bodyA=self._robot):
            slot = self._foot_slot.get(contact[3])
            # contact[2] is the other body: a foot touching another leg is not ground contact.
            if slot is not None and contact[2] != self._robot:
                forces[slot] += contact[9]
        return forces

    def read(self, body: BodyState, sources: Sequence[SoundSource], time: float) -> SensorReading:
        """Sample every sensor for the robot in ``body`` and the sound ``sources``."""
        config = self._config
        values = np.zeros(len(SENSOR_LABELS))
        noise = self._rng.normal(size=len(self._mounts) + 1)
        first_foot = SENSOR_INDEX["FC1"]
        values[first_foot : first_foot + len(LEGS)] = np.clip(
            self.foot_contact_forces() / config.fc_full_scale_n, 0.0, 1.0
        )
        self._read_infrared(body, noise[: len(self._mounts)], values)
        self._read_light(body, values)
        rotation = body.base_rotation
        values[SENSOR_INDEX["GR"]] = float((rotation.T @ body.angular_velocity)[2])
        values[SENSOR_INDEX["IM"]] = math.asin(float(np.clip(rotation[2, 0], -1.0, 1.0)))
        values[SENSOR_INDEX["UD"]] = 1.0 if rotation[2, 2] < 0 else 0.0
        values[SENSOR_INDEX["I"]] = config.current_per_torque_a_nm * float(
            np.sum(np.abs(body.joint_effort))
        )
        values[SENSOR_INDEX["AW"]] = aw_response(
            body.tail_tip,
            sources,
            config.aw_centre_hz,
            config.aw_bandwidth_octaves,
            config.aw_distance_scale_m,
            noise=config.aw_noise_std * noise[-1],
        )
        return SensorReading(
            values=values,
            aw=float(values[SENSOR_INDEX["AW"]]),
            ir7=float(values[SENSOR_INDEX["IR7"]]),
            time=time,
        )

    def _read_infrared(self, body: BodyState, noise: np.ndarray, values: np.ndarray) -> None:
        frames = self._mount_frames(body)
        starts = np.empty((len(self._mounts), 3))
        directions = np.empty((len(self._mounts), 3))
        for i, (mount, link) in enumerate(zip(self._mounts, self._mount_links)):
            origin, rotation = frames[link]
            starts[i] = origin + rotation @ np.asarray(mount.position)
            directions[i] = rotation @ np.asarray(mount.direction)
        distances = self._rays.distances(starts, directions)
        readings = ir_reading(distances, self._rays.ranges)
        readings = np.clip(readings + self._config.ir_noise_std * noise, 0.0, 1.0)
        for mount, value in zip(self._mounts, readings):
            values[SENSOR_INDEX[mount.label]] = value

    def _read_light(self, body: BodyState, values: np.ndarray) -> None:
        origin, rotation = body.base_position, body.base_rotation
        for light in self._lights:
            values[SENSOR_INDEX[light.label]] = ldr_reading(
                origin + rotation @ np.asarray(light.position),
                rotation @ np.asarray(light.direction),
                self._lamp,
                self._config.lamp_intensity,
                self._config.ldr_distance_scale_m,
            )

    def _mount_frames(self, body: BodyState) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """World position and rotation of every link carrying an infrared sensor."""
        frames = {-1: (body.base_position, body.base_rotation)}
        others = sorted({link for link in self._mount_links if link != -1})
        states = self._client.getLinkStates(self._robot, others, computeForwardKinematics=1)
        for link, state in zip(others, states):
            frames[link] = (np.asarray(state[4], dtype=float), rotation_matrix(state[5]))
        return frames
