"""PyBullet simulation of AMOS, its 20 sensors and the predator scenario (no ROS).

One :class:`AmosSimulation` owns one PyBullet client (DIRECT by default). A control tick is
``substeps = round(physics_hz / rate_hz)`` physics steps of ``1 / (rate_hz * substeps)`` s each, so
that a tick lasts exactly ``1 / rate_hz`` of simulated time (17 steps of 1/238 s at 14 Hz).
Each physics step the simulation applies the tibia spring-dampers; once per tick it holds the
servo targets (POSITION_CONTROL with explicit torques and a speed limit), updates the predator
and samples the sensors (:class:`~amos_sim_bridge.sensors.SensorSuite`) at the end of the tick.

What PyBullet prints at import, connect and load is captured (``pybullet_io``) and kept in
``AmosSimulation.pybullet_output``; messages printed later, while stepping, are not captured.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from amos_common.names import TICK_RATE_HZ
from amos_common.robot import JOINT_NAMES, LEGS
from amos_common.validation import finite
from amos_description.geometry import rotation_matrix
from amos_description.robot_model import (
    BASE_LINK,
    PYBULLET_URDF_PATH,
    SPRING_JOINT_NAMES,
    TAIL_TIP_LINK,
    foot_link,
)
from amos_description.robot_table import ROBOT

from amos_sim_bridge.predator import Predator, ScenarioConfig, ScenarioStatus, scenario_rng
from amos_sim_bridge.pybullet_io import captured_c_output, load_pybullet
from amos_sim_bridge.sensors import (
    ROBOT_COLLISION_GROUP,
    BodyState,
    SensorReading,
    SensorSuite,
)
from amos_sim_bridge.world import DEFAULT_WORLD, ArenaConfig, World, check_world

__all__ = [
    "AmosSimulation",
    "ArenaConfig",
    "ScenarioConfig",
    "ScenarioStatus",
    "SensorReading",
    "SimConfig",
]

#: Ground friction coefficient default (Bullet multiplies it with the foot's).
GROUND_FRICTION = 1.0
#: The robot is dropped from this far above its standing height.
SPAWN_CLEARANCE_M = 0.003
#: The explicit tibia spring on its leaf link of mass m stays stable at time step dt while
#: k dt^2 / m is small (measured: fine at 1.3, i.e. 200 Hz physics; explodes at 2.1, 160 Hz).
MAX_SPRING_STIFFNESS_NUMBER = 1.4


@dataclass(frozen=True)
class SimConfig:
    """Simulation, servo and sensor settings (the robot itself is ``robot_model.ROBOT``)."""

    rate_hz: float = TICK_RATE_HZ
    physics_hz: float = 240.0
    #: Bullet's constraint-solver iterations per physics step (its default 50 costs about 1.5x
    #: the time for the same gait; docs/simulation.md).
    solver_iterations: int = 20
    gravity_m_s2: float = 9.81
    # Servos: POSITION_CONTROL, targets held between ticks.
    servo_speed_limit_rad_s: float = ROBOT.servo_speed_rad_s
    #: Position gain as a rate: the servo's velocity demand is bandwidth * position error.
    servo_bandwidth_1_s: float = 30.0
    servo_velocity_gain: float = 1.0
    #: Multiplies every servo's maximum torque from the URDF.
    servo_torque_scale: float = 1.0
    ground_friction: float = GROUND_FRICTION
    # Where the robot starts (its front part), on the ground plane.
    start_x_m: float = 0.0
    start_y_m: float = 0.0
    start_yaw_rad: float = 0.0
    # Sensors.
    #: Foot contact reading 1 at this normal force (N) and above.
    fc_full_scale_n: float = 10.0
    ir_noise_std: float = 0.01
    lamp_position: tuple[float, float, float] = (2.0, 0.0, 0.5)
    #: 0 turns the lamp off.
    lamp_intensity: float = 1.0
    ldr_distance_scale_m: float = 1.0
    aw_centre_hz: float = 300.0
    aw_bandwidth_octaves: float = 0.8
    aw_distance_scale_m: float = 2.5
    aw_noise_std: float = 0.03
    current_per_torque_a_nm: float = 0.5

    @property
    def substeps(self) -> int:
        return max(1, round(self.physics_hz / self.rate_hz))

    def validate(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            for number in value if isinstance(value, tuple) else (value,):
                finite(f"sim config: {f.name}", number)
        positive = (
            "rate_hz",
            "physics_hz",
            "solver_iterations",
            "servo_speed_limit_rad_s",
            "servo_bandwidth_1_s",
            "servo_torque_scale",
            "fc_full_scale_n",
            "ldr_distance_scale_m",
            "aw_centre_hz",
            "aw_bandwidth_octaves",
            "aw_distance_scale_m",
        )
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"sim config: {name} must be > 0, got {getattr(self, name)}")
        for name in (
            "gravity_m_s2",
            "servo_velocity_gain",
            "ground_friction",
            "ir_noise_std",
            "lamp_intensity",
            "aw_noise_std",
            "current_per_torque_a_nm",
        ):
            if getattr(self, name) < 0:
                raise ValueError(f"sim config: {name} must be >= 0, got {getattr(self, name)}")
        if self.physics_hz < self.rate_hz:
            raise ValueError(
                f"sim config: physics_hz ({self.physics_hz}) must be at least "
                f"rate_hz ({self.rate_hz})"
            )
        if len(self.lamp_position) != 3:
            raise ValueError(
                f"sim config: lamp_position must be (x, y, z), got {self.lamp_position}"
            )
        dt = 1.0 / (self.rate_hz * self.substeps)
        stiffness = ROBOT.spring_stiffness_n_m * dt * dt / ROBOT.foot_mass_kg
        if stiffness > MAX_SPRING_STIFFNESS_NUMBER:
            raise ValueError(
                f"sim config: physics_hz {self.physics_hz} is too low for the tibia springs "
                f"(k dt^2/m = {stiffness:.2f} > {MAX_SPRING_STIFFNESS_NUMBER}); raise physics_hz"
            )


class AmosSimulation:
    """The AMOS hexapod on a ground plane, with an optional predator (see predator.py)."""

    def __init__(
        self,
        config: SimConfig = SimConfig(),
        scenario: ScenarioConfig | None = ScenarioConfig(),
        seed: int = 0,
        gui: bool = False,
        world: str = DEFAULT_WORLD,
        arena: ArenaConfig = ArenaConfig(),
    ) -> None:
        config.validate()
        check_world(world)
        if scenario is not None:
            scenario.validate()
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        self.config = config
        self.scenario_config = scenario
        self.seed = int(seed)
        self.substeps = config.substeps
        self.tick_s = 1.0 / config.rate_hz
        self.physics_dt = self.tick_s / self.substeps
        self.tick = 0
        self.time = 0.0
        self._rng = np.random.default_rng(self.seed)
        self._client: Any = None
        self._pybullet = load_pybullet()
        self._connect(gui)
        links = self._index_joints()
        self._bind_physics_calls()
        self._prepare_robot(links)
        self.world_name = world
        #: The walls and boxes around the robot (none in the open world); see world.py.
        self.world = World.build(
            self._client, world, self.seed, arena, (config.start_x_m, config.start_y_m)
        )
        self._sensors = SensorSuite(self._client, self.robot, links, self._feet, config, self._rng)

        self._command = self.standing_posture()
        self.apply_command(self._command)
        self._update_kinematics()
        self.predator: Predator | None = None
        if scenario is not None:
            self.predator = Predator(
                self._client,
                scenario,
                self._tail_tip,
                self._heading(),
                self.tick_s,
                rng=scenario_rng(self.seed),
            )
            # The speaker is carried: walls and boxes do not stop it (the IR rays still see it).
            self.world.let_through(self.predator.body)
        self._sample()

    def _connect(self, gui: bool) -> None:
        """The client, the ground plane and the robot (what PyBullet prints is captured)."""
        config = self.config
        pybullet = self._pybullet.module
        with captured_c_output() as output:
            mode = pybullet.GUI if gui else pybullet.DIRECT
            client = self._pybullet.bullet_client.BulletClient(connection_mode=mode)
            self._client = client
            client.setPhysicsEngineParameter(
                fixedTimeStep=self.physics_dt,
                numSubSteps=1,
                numSolverIterations=int(config.solver_iterations),
                deterministicOverlappingPairs=1,
            )
            client.setGravity(0.0, 0.0, -config.gravity_m_s2)
            plane = client.createCollisionShape(client.GEOM_PLANE)
            self.ground = client.createMultiBody(0.0, plane)
            client.changeDynamics(self.ground, -1, lateralFriction=config.ground_friction)
            yaw = config.start_yaw_rad
            self.robot = client.loadURDF(
                str(PYBULLET_URDF_PATH),
                basePosition=[
                    config.start_x_m,
                    config.start_y_m,
                    ROBOT.standing_height_m + SPAWN_CLEARANCE_M,
                ],
                baseOrientation=[0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)],
                # Every link collides with every other except its parent (they overlap at
                # the joint): legs cannot pass through each other or through the body.
                flags=client.URDF_USE_INERTIA_FROM_FILE
                | client.URDF_USE_SELF_COLLISION
                | client.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT,
            )
        self.pybullet_output = self._pybullet.banner + output.text

    def _index_joints(self) -> dict[str, int]:
        """Joint and link indices by name, and the servo limits and torques from the URDF;
        returns the link indices (the base link -1)."""
        client = self._client
        joints: dict[str, int] = {}
        links: dict[str, int] = {BASE_LINK: -1}
        lower, upper, torque = {}, {}, {}
        for index in range(client.getNumJoints(self.robot)):
            info = client.getJointInfo(self.robot, index)
            name = info[1].decode()
            joints[name] = index
            links[info[12].decode()] = index
            lower[name], upper[name], torque[name] = info[8], info[9], info[10]
        missing = [n for n in JOINT_NAMES + SPRING_JOINT_NAMES if n not in joints]
        if missing:
            raise ValueError(
                f"{PYBULLET_URDF_PATH} lacks joints {', '.join(missing)}; regenerate it"
            )
        self._servo = [joints[n] for n in JOINT_NAMES]
        self._spring = [joints[n] for n in SPRING_JOINT_NAMES]
        self._lower = np.array([lower[n] for n in JOINT_NAMES])
        self._upper = np.array([upper[n] for n in JOINT_NAMES])
        self._torque = np.array([torque[n] for n in JOINT_NAMES]) * self.config.servo_torque_scale
        self._feet = [links[foot_link(leg)] for leg in LEGS]
        self._links = links
        self._leg_of_link = {
            index: name.rsplit("_", 1)[1]
            for name, index in links.items()
            if name.rsplit("_", 1)[-1] in LEGS
        }
        self._base_mass = client.getDynamicsInfo(self.robot, -1)[0]
        self._link_masses = np.array(
            [
                client.getDynamicsInfo(self.robot, i)[0]
                for i in range(client.getNumJoints(self.robot))
            ]
        )
        return links

    def _bind_physics_calls(self) -> None:
        """The per-physics-step calls, bound once: they skip the client wrapper's lookup."""
        pybullet = self._pybullet.module
        cid = self._client._client
        self._position_control = pybullet.POSITION_CONTROL
        self._velocity_control = pybullet.VELOCITY_CONTROL
        self._torque_control = pybullet.TORQUE_CONTROL
        self._get_joint_states = functools.partial(pybullet.getJointStates, physicsClientId=cid)
        self._set_motors = functools.partial(
            pybullet.setJointMotorControlArray, physicsClientId=cid
        )
        self._step = functools.partial(pybullet.stepSimulation, physicsClientId=cid)
        self._set_motor = functools.partial(pybullet.setJointMotorControl2, physicsClientId=cid)
        self._position_gain = self.config.servo_bandwidth_1_s * self.physics_dt
        self._k = ROBOT.spring_stiffness_n_m
        self._c = ROBOT.spring_damping_n_s_m
        self._spring_zeros = [0.0] * len(self._spring)

    def _prepare_robot(self, links: dict[str, int]) -> None:
        """Collision groups (the IR rays ignore the robot), friction anchors on the feet, every
        joint at 0 and the springs' own motors off."""
        client = self._client
        for link in links.values():
            client.setCollisionFilterGroupMask(self.robot, link, ROBOT_COLLISION_GROUP, 0xFFFF)
        for link in self._feet:
            # Friction anchors keep a loaded foot where it is: without them a standing robot
            # creeps (about 1 mm/s) through Bullet's soft friction constraints.
            client.changeDynamics(self.robot, link, frictionAnchor=1)
        for index in self._servo + self._spring:
            client.resetJointState(self.robot, index, 0.0, 0.0)
        client.setJointMotorControlArray(
            self.robot,
            self._spring,
            client.VELOCITY_CONTROL,
            targetVelocities=[0.0] * len(self._spring),
            forces=[0.0] * len(self._spring),
        )

    # --- commands and stepping -----------------------------------------------------------

    def standing_posture(self) -> np.ndarray:
        """The safe posture (all zeros: standing), in ``JOINT_NAMES`` order."""
        return np.zeros(len(JOINT_NAMES))

    def apply_command(self, positions: np.ndarray) -> None:
        """Servo targets (rad, ``JOINT_NAMES`` order), held until the next command; clipped to
        the joint limits."""
        targets = np.asarray(positions, dtype=float)
        if targets.shape != (len(JOINT_NAMES),):
            raise ValueError(
                f"apply_command needs {len(JOINT_NAMES)} positions in JOINT_NAMES order, "
                f"got shape {targets.shape}"
            )
        if not np.all(np.isfinite(targets)):
            raise ValueError(f"apply_command: positions must be finite, got {targets}")
        targets = np.clip(targets, self._lower, self._upper)
        self._command = targets
        control, position_control = self._set_motor, self._position_control
        for index, target, torque in zip(self._servo, targets, self._torque):
            control(
                self.robot,
                index,
                position_control,
                targetPosition=float(target),
                targetVelocity=0.0,
                force=float(torque),
                maxVelocity=self.config.servo_speed_limit_rad_s,
                positionGain=self._position_gain,
                velocityGain=self.config.servo_velocity_gain,
            )

    def step(self) -> None:
        """One control tick: the physics substeps, the scenario, then the sensors."""
        robot, springs, zeros = self.robot, self._spring, self._spring_zeros
        get_states, set_motors, step = self._get_joint_states, self._set_motors, self._step
        k, c = self._k, self._c
        velocity_control, torque_control = self._velocity_control, self._torque_control
        for _ in range(self.substeps):
            # The tibia spring-dampers: the spring force -k x as a joint force; the damper as the
            # joint's velocity motor (target 0) capped at c |v|, which Bullet solves implicitly,
            # so that it never overshoots (an explicit -c v on the light foot would go unstable).
            states = get_states(robot, springs)
            set_motors(
                robot,
                springs,
                velocity_control,
                targetVelocities=zeros,
                forces=[c * abs(s[1]) for s in states],
            )
            set_motors(robot, springs, torque_control, forces=[-k * s[0] for s in states])
            step()
        self.tick += 1
        self.time = self.tick * self.tick_s
        self._update_kinematics()
        if self.predator is not None:
            self.predator.update(self.time, self._tail_tip, self._heading())
        self._sample()

    # --- state ---------------------------------------------------------------------------

    def _update_kinematics(self) -> None:
        client = self._client
        position, orientation = client.getBasePositionAndOrientation(self.robot)
        self._base_position = np.asarray(position, dtype=float)
        self._base_orientation = np.asarray(orientation, dtype=float)
        self._base_rotation = rotation_matrix(orientation)
        tip = client.getLinkState(
            self.robot, self._links[TAIL_TIP_LINK], computeForwardKinematics=1
        )
        self._tail_tip = np.asarray(tip[4], dtype=float)

    def _heading(self) -> np.ndarray:
        """The front part's forward axis, in the world frame."""
        return self._base_rotation[:, 0]

    def _sample(self) -> None:
        client = self._client
        self._joint_position, self._joint_velocity, self._joint_effort = self._joint_arrays(
            self._servo
        )
        linear, angular = client.getBaseVelocity(self.robot)
        self._linear = np.asarray(linear, dtype=float)
        self._angular = np.asarray(angular, dtype=float)

        sources = self.predator.sound_sources() if self.predator is not None else []
        body = BodyState(
            base_position=self._base_position,
            base_rotation=self._base_rotation,
            angular_velocity=self._angular,
            joint_effort=self._joint_effort,
            tail_tip=self._tail_tip,
        )
        self._reading = self._sensors.read(body, sources, self.time)

    def foot_contact_forces(self) -> np.ndarray:
        """Normal contact force (N) on each foot (R1 R2 R3 L1 L2 L3), last physics step."""
        return self._sensors.foot_contact_forces()

    def foot_states(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions (6x3, m) of the foot sphere centres and velocities (6x3, m/s) of the
        spheres' lowest points (where they touch the ground; zero when a foot neither slips nor
        rolls), R1 R2 R3 L1 L2 L3."""
        states = self._client.getLinkStates(
            self.robot, self._feet, computeLinkVelocity=1, computeForwardKinematics=1
        )
        centres = np.empty((len(self._feet), 3))
        velocities = np.empty((len(self._feet), 3))
        down = np.array([0.0, 0.0, -ROBOT.foot_radius_m])
        for i, state in enumerate(states):
            com = np.asarray(state[0])
            centres[i] = com + rotation_matrix(state[1]) @ np.array(
                [0.0, 0.0, -ROBOT.foot_centre_below_com_m]
            )
            lever = centres[i] + down - com
            velocities[i] = np.asarray(state[6]) + np.cross(np.asarray(state[7]), lever)
        return centres, velocities

    def obstacle_distance(self) -> float:
        """Metres from the nearest point of the robot (any link) to the nearest wall or box;
        inf in the open world."""
        return self.world.distance(self.robot, self._base_position)

    def world_contacts(self) -> int:
        """Contact points between the robot and the walls or boxes, last physics step."""
        return self.world.contacts(self.robot)

    def leg_contacts(self) -> list[tuple[str, str]]:
        """Pairs of legs (e.g. ``("L1", "L2")``) with links touching each other, last physics
        step (self-collision between legs is on; a leg never touches its own links)."""
        pairs = set()
        for contact in self._client.getContactPoints(self.robot, self.robot):
            a, b = self._leg_of_link.get(contact[3]), self._leg_of_link.get(contact[4])
            if a is not None and b is not None and a != b:
                pairs.add((min(a, b), max(a, b)))
        return sorted(pairs)

    def centre_of_mass(self) -> np.ndarray:
        """World position (m) of the whole robot's centre of mass."""
        links = list(range(self._client.getNumJoints(self.robot)))
        states = self._client.getLinkStates(self.robot, links, computeForwardKinematics=1)
        total = self._base_mass * self._base_position
        for mass, state in zip(self._link_masses, states):
            total = total + mass * np.asarray(state[0], dtype=float)
        return total / (self._base_mass + float(np.sum(self._link_masses)))

    def sensors(self) -> SensorReading:
        """The 20 readings sampled at the end of the last tick (``SENSOR_LABELS`` order)."""
        reading = self._reading
        return SensorReading(reading.values.copy(), reading.aw, reading.ir7, reading.time)

    def joint_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (rad), velocity (rad/s) and applied torque (N m), ``JOINT_NAMES`` order."""
        return (
            self._joint_position.copy(),
            self._joint_velocity.copy(),
            self._joint_effort.copy(),
        )

    def spring_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The passive tibia springs (``SPRING_JOINT_NAMES`` order): extension (m, positive =
        longer), its rate (m/s) and the force applied to it in the last physics step (N)."""
        return self._joint_arrays(self._spring)

    def _joint_arrays(self, joints: Sequence[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and applied motor force or torque of the PyBullet ``joints``."""
        states = self._client.getJointStates(self.robot, joints)
        return (
            np.array([s[0] for s in states]),
            np.array([s[1] for s in states]),
            np.array([s[3] for s in states]),
        )

    def joint_command(self) -> np.ndarray:
        """The targets (after clipping) the servos are holding."""
        return self._command.copy()

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper servo limits (rad) from the URDF, ``JOINT_NAMES`` order."""
        return self._lower.copy(), self._upper.copy()

    def body_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and xyzw quaternion of the front body part (the base link), world."""
        return self._base_position.copy(), self._base_orientation.copy()

    def body_twist(self) -> tuple[np.ndarray, np.ndarray]:
        """Linear (m/s) and angular (rad/s) velocity of the front body part, world frame."""
        return self._linear.copy(), self._angular.copy()

    def tail_tip_position(self) -> np.ndarray:
        """World position of the tail tip (where IR7 and AW sit)."""
        return self._tail_tip.copy()

    def predator_distance(self) -> float:
        """Horizontal distance (m) from the tail tip to the speaker's side surface; inf when
        there is no predator."""
        if self.predator is None:
            return math.inf
        return self.predator.distance(self._tail_tip)

    def scenario_status(self) -> ScenarioStatus:
        """The predator scenario's state. Without a predator: "waiting" forever (never
        finished, so a caller that stops when the scenario finishes keeps running)."""
        if self.predator is None:
            return ScenarioStatus(
                attack=0, phase="waiting", sound_on=False, tone_hz=0.0, finished=False
            )
        return self.predator.status(self.time)

    @property
    def client(self) -> Any:
        """The PyBullet client (for tools; the simulation owns it)."""
        return self._client

    def close(self) -> None:
        if self._client is not None:
            with contextlib.suppress(Exception):
                self._client.disconnect()
            self._client = None

    def __enter__(self) -> AmosSimulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()
