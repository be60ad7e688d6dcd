"""The emulated servo bus on a pseudo-terminal: ``bus_emulator --link PATH``.

:class:`EmulatorLink` opens a pty, points ``PATH`` (a symlink) at its slave side and answers
the Protocol 2.0 instruction packets written there with :class:`~amos_hardware.emulator.
BusEmulator`, each reply written once its wire time has passed (``time.sleep``-style waits,
no busy loop). dynamixel_sdk (or the hardware bridge) opens ``PATH`` as if it were the USB
adapter. :meth:`EmulatorLink.unplug` closes the pty and removes the link, as pulling the
adapter would (the client's next read or write raises ``serial.SerialException``);
:meth:`EmulatorLink.replug` opens a new pty behind the same path.

Physics: ``first-order`` steps every servo's own motion model at 100 Hz of wall time; ``sim``
runs the PyBullet simulation (``amos_sim_bridge.simulation``, imported only then, in a child
process so that its steps never hold up a reply), stepped after each goal write at up to
``--rate-hz``: the goals of torque-enabled servos are its joint command (servo k in ascending
ID order = joint k of ``JOINT_NAMES``, identity calibration), a servo with torque off holds
its present position as its target (PyBullet has no limp servo here), and the joint states and
the 20 sensor values are copied back after each step.

Faults can be driven from outside through ``--control FIFO`` (one command a line: ``silence
ID``, ``unsilence ID``, ``corrupt N [ID]``, ``error ID BITS``, ``voltage ID VOLTS``,
``freeze``, ``unfreeze``, ``unplug``, ``replug``).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import json
import math
import os
import select
import signal
import stat
import sys
import threading
import time
import tty
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from amos_hardware import control_table as ct
from amos_hardware import protocol as p
from amos_hardware.emulator import BusEmulator

#: Wall-clock rate of the first-order physics thread.
FIRST_ORDER_RATE_HZ = 100.0


class EmulatorLink:
    """Serves ``bus`` on a pty whose slave ``link`` points at.

    Use as a context manager, or :meth:`start` (returns once the link exists and the server
    thread runs, so a client may open ``link`` right away) and :meth:`stop`.
    """

    def __init__(self, link: str | os.PathLike[str], bus: BusEmulator) -> None:
        self.link = Path(link)
        self.bus = bus
        self.parser = p.PacketParser()
        self._lock = threading.Lock()
        self._master: int | None = None
        self._slave: int | None = None
        self.slave_name = ""
        #: +1 on every unplug/replug: replies computed for an older pty are not sent.
        self._generation = 0
        self._stopping = threading.Event()
        self._ready = threading.Event()
        self._wake_read, self._wake_write = os.pipe()
        self._thread: threading.Thread | None = None
        self._heartbeat: threading.Thread | None = None
        self.write_errors = 0

    # --- life cycle ------------------------------------------------------------------------

    def start(self) -> EmulatorLink:
        """Open the pty, make the link, start serving; returns when a client may connect."""
        if self._thread is not None:
            raise RuntimeError("the emulator link is already started")
        if self.link.exists() and not self.link.is_symlink():
            raise FileExistsError(f"{self.link} exists and is not a symlink; not replacing it")
        self._open_pty()
        self._thread = threading.Thread(target=self._serve, name="bus-emulator", daemon=True)
        self._heartbeat = threading.Thread(
            target=self._beat, name="bus-emulator-heartbeat", daemon=True
        )
        self._thread.start()
        self._heartbeat.start()
        self._ready.set()
        return self

    def wait_ready(self, timeout: float = 5.0) -> bool:
        """Whether the link is up (waits up to ``timeout`` s)."""
        return self._ready.wait(timeout)

    def stop(self) -> None:
        """Stop serving, close the pty and remove the link (if it still points at it)."""
        self._stopping.set()
        self._wake()
        for thread in (self._thread, self._heartbeat):
            if thread is not None:
                thread.join(timeout=5.0)
        self._thread = self._heartbeat = None
        with self._lock:
            self._close_pty()
        for fd in (self._wake_read, self._wake_write):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._ready.clear()

    def __enter__(self) -> EmulatorLink:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def plugged(self) -> bool:
        return self._master is not None

    def unplug(self) -> None:
        """Pull the adapter: close the pty (the client gets I/O errors) and remove the link."""
        with self._lock:
            self._close_pty()
            self._generation += 1
            self.parser.reset()
        self._ready.clear()
        self._wake()

    def replug(self) -> None:
        """Plug an adapter back in: a new pty behind the same link."""
        with self._lock:
            if self._master is not None:
                return
        self._open_pty()
        self._ready.set()
        self._wake()

    # --- the pty ---------------------------------------------------------------------------

    def _open_pty(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        os.set_blocking(master, False)
        name = os.ttyname(slave)
        temporary = self.link.with_name(f".{self.link.name}.{os.getpid()}.tmp")
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()
        os.symlink(name, temporary)
        os.replace(temporary, self.link)
        with self._lock:
            self._master, self._slave, self.slave_name = master, slave, name
            self._generation += 1

    def _close_pty(self) -> None:
        """Close both sides and remove the link if it is ours (caller holds ``_lock``)."""
        for fd in (self._master, self._slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = None
        with contextlib.suppress(OSError):
            if self.link.is_symlink() and os.readlink(self.link) == self.slave_name:
                self.link.unlink()

    def _wake(self) -> None:
        with contextlib.suppress(OSError):
            os.write(self._wake_write, b"x")

    # --- serving ---------------------------------------------------------------------------

    def _beat(self) -> None:
        """The bus's heartbeat: while this process does not run, its devices' clock stops."""
        self.bus.beat()
        while not self._stopping.wait(self.bus.stalls.period_s):
            self.bus.beat()

    def _serve(self) -> None:
        while not self._stopping.is_set():
            with self._lock:
                master, generation = self._master, self._generation
            watched = [self._wake_read] if master is None else [self._wake_read, master]
            try:
                ready, _, _ = select.select(watched, [], [], 0.5)
            except (OSError, ValueError):
                continue  # the pty was closed (unplug) while we waited on it
            if self._wake_read in ready:
                with contextlib.suppress(OSError):
                    os.read(self._wake_read, 64)
                continue
            if master is None or master not in ready:
                continue
            with self._lock:
                if self._master != master or self._generation != generation:
                    continue  # unplugged (or replugged) meanwhile: read the new pty next time
                read_failed = False
                try:
                    data = os.read(master, 4096)
                except OSError as error:
                    data = b""
                    read_failed = error.errno not in (errno.EAGAIN, errno.EINTR)
            if read_failed:
                self._stopping.wait(0.01)  # EIO (no slave open): do not spin
            if not data:
                continue
            arrival = time.monotonic()
            for packet in self.parser.feed(data):
                arrival = self._answer(packet, arrival, generation)

    def _answer(self, packet: p.Packet | p.CorruptPacket, arrival: float, generation: int) -> float:
        """Send ``packet``'s replies at their wire times; returns when the bus is free again."""
        replies = self.bus.handle(packet, now=arrival)
        due = arrival
        if not replies:
            return max(arrival, time.monotonic())
        for reply in replies:
            due += reply.delay_s
            wait = due - time.monotonic()
            if wait > 0 and self._stopping.wait(wait):
                return due
            self._send(reply.data, generation)
        return max(due, time.monotonic())

    def _send(self, data: bytes, generation: int) -> None:
        with self._lock:
            if self._master is None or self._generation != generation:
                return
            try:
                os.write(self._master, data)
            except OSError:
                # A full buffer (nobody reads) or a closing pty: the bytes are lost, as on a bus.
                self.write_errors += 1


# --- physics -------------------------------------------------------------------------------


class PhysicsThread:
    """Calls ``step()`` at ``rate_hz`` of wall time in a thread until :meth:`stop`."""

    def __init__(self, rate_hz: float, name: str) -> None:
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        self.period_s = 1.0 / rate_hz
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> PhysicsThread:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join(timeout=10.0)

    def step(self) -> None:
        raise NotImplementedError

    def _run(self) -> None:
        deadline = time.monotonic()
        while True:
            deadline += self.period_s
            now = time.monotonic()
            if deadline < now - self.period_s:
                deadline = now  # fell behind (suspended, slow step): do not catch up in a burst
            if self._stopping.wait(max(0.0, deadline - now)):
                return
            self.step()


class FirstOrderPhysics(PhysicsThread):
    """Every servo's own first-order motion model, stepped with the wall time elapsed."""

    def __init__(self, bus: BusEmulator, rate_hz: float = FIRST_ORDER_RATE_HZ) -> None:
        super().__init__(rate_hz, "bus-emulator-physics")
        self.bus = bus
        self._last = time.monotonic()

    def step(self) -> None:
        now = time.monotonic()
        self.bus.step(now - self._last)
        self._last = now


def counts_to_radians(counts: int) -> float:
    """Identity calibration: joint angle (rad) of a servo position (counts)."""
    return (counts - ct.CENTRE_COUNTS) * ct.RAD_PER_COUNT


def radians_to_counts(radians: float) -> float:
    """Identity calibration: servo position (counts, not rounded) of a joint angle (rad)."""
    return radians / ct.RAD_PER_COUNT + ct.CENTRE_COUNTS


def _json_number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


@dataclasses.dataclass(frozen=True)
class WorldState:
    """What the simulated world hands back after a step: joint positions (rad), velocities
    (rad/s), efforts (N m) in JOINT_NAMES order, and the 20 sensor values."""

    positions: list[float]
    velocities: list[float]
    efforts: list[float]
    sensors: list[float]


def simulated_world(connection: Any, rate_hz: float, seed: int, log_path: str | None) -> None:
    """The PyBullet AMOS with the predator scenario, in a process of its own: each joint command
    received is applied and stepped, and the new state sent back; None ends it. Only here is the
    simulator imported."""
    import numpy as np
    from amos_sim_bridge.simulation import AmosSimulation, ScenarioConfig, SimConfig

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops it (a Ctrl-C reaches both)
    sim = AmosSimulation(SimConfig(rate_hz=rate_hz), ScenarioConfig(), seed=seed)
    log = open(log_path, "w", encoding="utf-8") if log_path else None
    try:
        connection.send(_world_state(sim))
        while (command := connection.recv()) is not None:
            sim.apply_command(np.asarray(command))
            sim.step()
            connection.send(_world_state(sim))
            if log is not None:
                log.write(json.dumps(_scenario_record(sim)) + "\n")
                log.flush()
    except EOFError:
        pass  # the emulator went away
    finally:
        sim.close()
        if log is not None:
            log.close()


def _world_state(sim: Any) -> WorldState:
    positions, velocities, efforts = sim.joint_states()
    return WorldState(
        [float(x) for x in positions],
        [float(x) for x in velocities],
        [float(x) for x in efforts],
        [float(v) for v in sim.sensors().values],
    )


def _scenario_record(sim: Any) -> dict[str, Any]:
    status = dataclasses.asdict(sim.scenario_status())
    position, orientation = sim.body_pose()
    return {
        "sim_time": sim.time,
        "wall_time": time.time(),
        "tick": sim.tick,
        **{k: (_json_number(v) if isinstance(v, float) else v) for k, v in status.items()},
        "predator_distance_m": _json_number(sim.predator_distance()),
        "body_position": [float(x) for x in position],
        "body_orientation_xyzw": [float(x) for x in orientation],
    }


class SimPhysics(PhysicsThread):
    """The PyBullet AMOS behind the servos and the sensor board.

    The simulation runs in a child process (:func:`simulated_world`): a PyBullet step holds its
    process's Python lock for milliseconds, longer than the bridge waits for a reply, and in the
    bus's own process every read falling into a step would go unanswered. This thread sends the
    joint command and copies the state back; it waits for the child without the lock."""

    def __init__(
        self,
        bus: BusEmulator,
        rate_hz: float = 14.0,
        seed: int = 0,
        scenario_log: str | os.PathLike[str] | None = None,
    ) -> None:
        super().__init__(rate_hz, "bus-emulator-sim")
        import multiprocessing

        from amos_common.robot import JOINT_NAMES

        servo_ids = sorted(bus.servos)
        if len(servo_ids) > len(JOINT_NAMES):
            raise ValueError(f"the simulated robot has {len(JOINT_NAMES)} joints, not more")
        self.bus = bus
        self.joint_count = len(JOINT_NAMES)
        #: Servo ID of each joint, JOINT_NAMES order (joints past the servos hold 0).
        self.servo_of_joint = servo_ids
        context = multiprocessing.get_context("spawn")  # no fork of a process with threads
        self._connection, child = context.Pipe()
        log = None if scenario_log is None else os.fspath(scenario_log)
        self._world = context.Process(
            target=simulated_world, args=(child, rate_hz, seed, log), daemon=True
        )
        self._world.start()
        child.close()
        self._copy_back(self._connection.recv(), initial=True)

    def close(self) -> None:
        with contextlib.suppress(BrokenPipeError, OSError):
            self._connection.send(None)
        self._world.join(timeout=10.0)
        if self._world.is_alive():
            self._world.kill()
        self._connection.close()

    def _run(self) -> None:
        """Step once per goal write, at most at ``rate_hz``, and at ``rate_hz`` while no goals
        come (a limp robot): the state changes in the gap after the bridge's tick, as a
        simulation's would between two of its ticks."""
        last = time.monotonic()
        while not self._stopping.is_set():
            written = self.bus.goals_written.wait(timeout=self.period_s)
            now = time.monotonic()
            if written:
                self.bus.goals_written.clear()
                if now - last < 0.5 * self.period_s:
                    continue  # faster than the tick rate: the goals wait for the next write
            elif now - last < self.period_s:
                continue
            last = now
            self.step()

    def command(self) -> list[float]:
        """The joint command: goals of torque-enabled servos, present positions of the others."""
        command = [0.0] * self.joint_count
        with self.bus.lock:
            for joint, servo_id in enumerate(self.servo_of_joint):
                servo = self.bus.servo(servo_id)
                counts = servo.goal_position if servo.torque_enabled else servo.present_position
                command[joint] = counts_to_radians(counts)
        return command

    def step(self) -> None:
        try:
            self._connection.send(self.command())
            state = self._connection.recv()
        except (EOFError, BrokenPipeError, OSError):
            self._stopping.set()  # the simulation process is gone: nothing moves any more
            return
        self._copy_back(state)

    def _copy_back(self, state: WorldState, initial: bool = False) -> None:
        with self.bus.lock:
            self.bus.tick()
            for joint, servo_id in enumerate(self.servo_of_joint):
                servo = self.bus.servo(servo_id)
                amperes = state.efforts[joint] / ct.TORQUE_CONSTANT_NM_PER_A
                servo.set_present_state(
                    radians_to_counts(state.positions[joint]),
                    round(state.velocities[joint] / ct.RAD_S_PER_VELOCITY_UNIT),
                    round(amperes / ct.AMPERE_PER_CURRENT_UNIT),
                )
                if initial:
                    servo.set(ct.GOAL_POSITION, servo.present_position)  # as at power-on
            if self.bus.sensor_board is not None:
                self.bus.sensor_board.set_values(state.sensors)


# --- the control FIFO ----------------------------------------------------------------------


def apply_control(command: str, link: EmulatorLink) -> str:
    """Run one control line on a running emulator; returns what it did (ValueError if bad)."""
    words = command.split()
    if not words:
        return ""
    bus, verb, args = link.bus, words[0], words[1:]
    try:
        if verb in ("silence", "unsilence") and len(args) == 1:
            bus.silence(int(args[0]), verb == "silence")
        elif verb == "corrupt" and len(args) in (1, 2):
            bus.corrupt_replies(int(args[0]), int(args[1]) if len(args) == 2 else None)
        elif verb == "error" and len(args) == 2:
            bus.set_hardware_error(int(args[0]), int(args[1], 0))
        elif verb == "voltage" and len(args) == 2:
            bus.set_voltage(int(args[0]), float(args[1]))
        elif verb in ("freeze", "unfreeze") and not args:
            bus.freeze_sensors(verb == "freeze")
        elif verb == "unplug" and not args:
            link.unplug()
        elif verb == "replug" and not args:
            link.replug()
        else:
            raise ValueError(f"unknown control command {command!r}")
    except KeyError as error:
        raise ValueError(f"{command!r}: no such device ({error})") from error
    return command.strip()


class ControlFifo:
    """Reads control lines from a FIFO (created if missing, removed on close if created)."""

    def __init__(self, path: str | os.PathLike[str], link: EmulatorLink) -> None:
        self.path = Path(path)
        self.link = link
        self.created = False
        if self.path.exists():
            if not stat.S_ISFIFO(self.path.stat().st_mode):
                raise FileExistsError(f"{self.path} exists and is not a FIFO")
        else:
            os.mkfifo(self.path)
            self.created = True
        # Read-write: the open does not wait for a writer, and a writer closing is no EOF.
        self._fd = os.open(self.path, os.O_RDWR | os.O_NONBLOCK)
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bus-emulator-control", daemon=True)

    def start(self) -> ControlFifo:
        self._thread.start()
        return self

    def _run(self) -> None:
        pending = b""
        while not self._stopping.is_set():
            ready, _, _ = select.select([self._fd], [], [], 0.2)
            if not ready:
                continue
            try:
                pending += os.read(self._fd, 4096)
            except BlockingIOError:
                continue
            *lines, pending = pending.split(b"\n")
            for line in lines:
                text = line.decode("utf-8", "replace")
                try:
                    done = apply_control(text, self.link)
                except ValueError as error:
                    print(f"bus_emulator: control: {error}", file=sys.stderr, flush=True)
                    continue
                if done:
                    print(f"bus_emulator: control: {done}", flush=True)

    def close(self) -> None:
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        with contextlib.suppress(OSError):
            os.close(self._fd)
        if self.created:
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()


# --- the executable ------------------------------------------------------------------------


def parse_ids(text: str) -> list[int]:
    """IDs from ``"1-20"``, ``"1,2,5-7"`` and the like."""
    ids: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            low, high = (int(x) for x in part.split("-", 1))
            ids.extend(range(low, high + 1))
        else:
            ids.append(int(part))
    if not ids or len(set(ids)) != len(ids):
        raise argparse.ArgumentTypeError(f"need distinct IDs, got {text!r}")
    if not all(0 <= i <= p.MAX_DEVICE_ID for i in ids):
        raise argparse.ArgumentTypeError(f"IDs are 0..{p.MAX_DEVICE_ID}, got {text!r}")
    return ids


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bus_emulator",
        description="An emulated Dynamixel Protocol 2.0 servo bus (XM430-W350 servos and the "
        "sensor board) on a pseudo-terminal, for the hardware bridge's tests and dry-runs.",
    )
    parser.add_argument("--link", required=True, help="symlink to create to the pty's slave")
    parser.add_argument(
        "--baud",
        type=int,
        default=ct.DEFAULT_BAUD_RATE,
        choices=sorted(ct.BAUD_RATE_CODES),
        help="bus baud rate: the servos answer at it (default %(default)s)",
    )
    parser.add_argument("--ids", type=parse_ids, default=list(range(1, 21)), help="servo IDs")
    parser.add_argument("--sensor-board-id", type=int, default=100)
    parser.add_argument(
        "--return-delay-us",
        type=float,
        default=500.0,
        help="the servos' initial Return Delay Time (factory: 500 us; the bridge sets 0)",
    )
    parser.add_argument("--physics", choices=("first-order", "sim"), default="first-order")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulation (sim)")
    parser.add_argument("--rate-hz", type=float, default=14.0, help="physics step of sim")
    parser.add_argument("--control", help="FIFO of fault commands (see the module's docstring)")
    parser.add_argument("--scenario-log", help="with sim: JSON line per physics step")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.scenario_log and args.physics != "sim":
        print("bus_emulator: --scenario-log needs --physics sim", file=sys.stderr)
        return 2
    bus = BusEmulator(
        servo_ids=args.ids,
        sensor_board_id=args.sensor_board_id,
        baud_rate=args.baud,
        return_delay_us=args.return_delay_us,
    )
    bus.report = lambda line: print(f"bus_emulator: {line}", flush=True)
    stopping = threading.Event()

    def request_stop(signum: int, frame: object) -> None:
        stopping.set()

    signal.signal(signal.SIGTERM, request_stop)
    signal.signal(signal.SIGINT, request_stop)
    with contextlib.ExitStack() as stack:
        physics: PhysicsThread
        if args.physics == "sim":
            sim = SimPhysics(
                bus, rate_hz=args.rate_hz, seed=args.seed, scenario_log=args.scenario_log
            )
            stack.callback(sim.close)
            physics = sim
        else:
            physics = FirstOrderPhysics(bus)
        link = stack.enter_context(EmulatorLink(args.link, bus))
        stack.callback(physics.stop)
        physics.start()
        if args.control:
            control = ControlFifo(args.control, link).start()
            stack.callback(control.close)
        print(
            f"bus_emulator: {len(args.ids)} servos, sensor board {args.sensor_board_id}, "
            f"{args.baud} baud, physics {args.physics}: {args.link} -> {link.slave_name}",
            flush=True,
        )
        while not stopping.wait(0.2):
            pass
    print("bus_emulator: stopped", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
