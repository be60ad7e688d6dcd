"""video.mp4 of a recorded run, as the paper has one: the robot walking, the predator
approaching (red while its sound is on) and an inset of ρ1 and v over the run.

    python -m amos_experiment.video RUN_DIR      (experiment.sh --video does it after the run)

A kinematic replay of the recording: the bag's odometry and joint_states pose the robot, its
predator marker places the speaker, each in a PyBullet client of its own (DIRECT mode, the CPU
renderer TinyRenderer, no GPU). Frames are rendered in worker processes and encoded with the
ffmpeg that imageio-ffmpeg ships. The resolution and frame rate are chosen so that the video
costs less than the run itself (docs/experiment.md has the measured times).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import math
import multiprocessing
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from amos_description.geometry import yaw_of
from amos_recorder.bag import BAG_FOLDER
from amos_recorder.recording import read_csv

WIDTH, HEIGHT = 256, 192
#: Frames per second of simulated time (the video plays in real time).
FPS = 4
#: The camera looks from the robot's left at a point behind it (between the robot and an
#: approaching predator) and follows it.
CAMERA_DISTANCE_M, CAMERA_YAW_DEG, CAMERA_PITCH_DEG = 1.5, 20.0, -25.0
CAMERA_BEHIND_M = 0.45
WORKERS = 2
INSET_PX = (100, 56)
SOUND_ON_RGBA = (0.9, 0.1, 0.1, 1.0)
SOUND_OFF_RGBA = (0.5, 0.5, 0.5, 1.0)


@dataclass(frozen=True)
class FrameState:
    """What one frame shows: the tick's time, the robot's pose and joints, the speaker."""

    t: float
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    joints: dict[str, float]
    predator: tuple[float, float, float] | None
    sound_on: bool
    speaker_size: tuple[float, float]  # radius, height (m)


def frame_states(run_dir: Path, fps: float = FPS) -> list[FrameState]:
    """One state per frame, at multiples of 1/fps of simulated time, from the run's bag."""
    from rosbags.highlevel import AnyReader

    odom, joints, markers = {}, {}, {}
    with AnyReader([run_dir / BAG_FOLDER]) as reader:
        wanted = [
            c
            for c in reader.connections
            if c.topic.endswith(("sim/odom", "/joint_states", "sim/predator_marker"))
        ]
        for connection, _, data in reader.messages(connections=wanted):
            message = reader.deserialize(data, connection.msgtype)
            stamp = message.header.stamp
            t = round(stamp.sec + stamp.nanosec * 1e-9, 6)
            if connection.topic.endswith("sim/odom"):
                p, q = message.pose.pose.position, message.pose.pose.orientation
                odom[t] = ((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
            elif connection.topic.endswith("joint_states"):
                joints[t] = dict(zip(message.name, (float(v) for v in message.position)))
            else:
                p = message.pose.position
                markers[t] = ((p.x, p.y, p.z), message.color.r > 0.7, message.scale)
    ticks = sorted(set(odom) & set(joints))
    if not ticks:
        raise ValueError(f"{run_dir / BAG_FOLDER} holds no odometry and joint_states")
    states = []
    index = 0
    for frame in range(int(ticks[-1] * fps) + 1):
        t = frame / fps
        while index + 1 < len(ticks) and ticks[index + 1] <= t + 1e-9:
            index += 1
        tick = ticks[index]
        marker = markers.get(tick)
        states.append(
            FrameState(
                t=tick,
                position=odom[tick][0],
                orientation=odom[tick][1],
                joints=joints[tick],
                predator=marker[0] if marker else None,
                sound_on=bool(marker and marker[1]),
                speaker_size=(marker[2].x / 2, marker[2].z) if marker else (0.05, 0.2),
            )
        )
    return states


class _Scene:
    """A PyBullet client holding the robot, a striped floor and the speaker."""

    def __init__(self) -> None:
        from amos_description.robot_model import PYBULLET_URDF_PATH
        from amos_sim_bridge.pybullet_io import captured_c_output, load_pybullet

        self.pb = load_pybullet().module
        pb = self.pb
        with captured_c_output():
            self.client = pb.connect(pb.DIRECT)
            self.robot = pb.loadURDF(
                str(PYBULLET_URDF_PATH), useFixedBase=True, physicsClientId=self.client
            )
        self.joints = {
            pb.getJointInfo(self.robot, i, physicsClientId=self.client)[1].decode(): i
            for i in range(pb.getNumJoints(self.robot, physicsClientId=self.client))
        }
        self._floor()
        self.speaker = None

    def _floor(self) -> None:
        """A floor with a checker texture of 0.25 m squares (one quad: cheap to render), so
        that walking shows."""
        import tempfile

        import matplotlib.image

        pb, client = self.pb, self.client
        squares = 48  # 12 m across
        checker = (np.indices((squares, squares)).sum(axis=0) % 2).astype(float)
        tile = np.kron(checker, np.ones((8, 8)))
        rgb = np.stack([0.78 + 0.12 * tile] * 3, axis=-1)
        with tempfile.NamedTemporaryFile(suffix=".png") as texture_file:
            matplotlib.image.imsave(texture_file.name, rgb)
            texture = pb.loadTexture(texture_file.name, physicsClientId=client)
        half = squares * 0.25 / 2
        floor = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=[half, half, 0.0005], physicsClientId=client
        )
        body = pb.createMultiBody(0, -1, floor, [0, 0, -0.0005], physicsClientId=client)
        pb.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=client)

    def render(self, state: FrameState) -> np.ndarray:
        pb, client = self.pb, self.client
        pb.resetBasePositionAndOrientation(
            self.robot, state.position, state.orientation, physicsClientId=client
        )
        for name, value in state.joints.items():
            if name in self.joints:
                pb.resetJointState(self.robot, self.joints[name], value, physicsClientId=client)
        if state.predator is not None:
            if self.speaker is None:
                radius, height = state.speaker_size
                shape = pb.createVisualShape(
                    pb.GEOM_CYLINDER, radius=radius, length=height, physicsClientId=client
                )
                self.speaker = pb.createMultiBody(
                    0, -1, shape, state.predator, physicsClientId=client
                )
            pb.resetBasePositionAndOrientation(
                self.speaker, state.predator, (0, 0, 0, 1), physicsClientId=client
            )
            pb.changeVisualShape(
                self.speaker,
                -1,
                rgbaColor=SOUND_ON_RGBA if state.sound_on else SOUND_OFF_RGBA,
                physicsClientId=client,
            )
        heading = yaw_of(state.orientation)
        target = (
            state.position[0] - CAMERA_BEHIND_M * math.cos(heading),
            state.position[1] - CAMERA_BEHIND_M * math.sin(heading),
            0.08,
        )
        view = pb.computeViewMatrixFromYawPitchRoll(
            target, CAMERA_DISTANCE_M, CAMERA_YAW_DEG, CAMERA_PITCH_DEG, 0, 2
        )
        projection = pb.computeProjectionMatrixFOV(50, WIDTH / HEIGHT, 0.05, 20)
        _, _, rgba, _, _ = pb.getCameraImage(
            WIDTH,
            HEIGHT,
            view,
            projection,
            renderer=pb.ER_TINY_RENDERER,
            shadow=0,
            flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(HEIGHT, WIDTH, 4)[:, :, :3]


def _render_chunk(states: list[FrameState]) -> list[np.ndarray]:
    scene = _Scene()
    return [scene.render(state) for state in states]


class Inset:
    """ρ1 and v over the whole run, drawn once; each frame adds a cursor at its time."""

    def __init__(self, t: list[float], rho1: list[float], v: list[float]) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        width, height = INSET_PX
        dpi = 100
        figure = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        axes = figure.add_axes((0.02, 0.04, 0.96, 0.92))
        axes.plot(t, v, color="tab:blue", linewidth=0.8, label="v")
        axes.plot(t, rho1, color="tab:red", linewidth=1.2, label="ρ1")
        axes.set_xlim(0, t[-1])
        axes.set_xticks([])
        axes.tick_params(labelsize=5, pad=1)
        axes.legend(fontsize=5, loc="upper left", frameon=False, handlelength=1)
        figure.canvas.draw()
        self.image = np.asarray(figure.canvas.buffer_rgba())[:, :, :3].copy()
        left = axes.transData.transform((0.0, 0.0))[0]
        right = axes.transData.transform((t[-1], 0.0))[0]
        self._x = (left, right, t[-1])
        plt.close(figure)

    def at(self, t: float) -> np.ndarray:
        image = self.image.copy()
        left, right, end = self._x
        column = round(left + (right - left) * min(max(t / end, 0.0), 1.0))
        image[:, max(0, min(column, image.shape[1] - 1))] = (40, 40, 40)
        return image


def render(run_dir: Path, out: Path | None = None, fps: float = FPS) -> Path:
    """Write ``video.mp4`` (or ``out``) of the run recorded in ``run_dir``."""
    import imageio_ffmpeg

    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / "video.mp4"
    states = frame_states(run_dir, fps)
    columns = read_csv(run_dir / "timeseries.csv")
    inset = Inset(columns["t"], columns["rho1"], columns["v"])
    chunks = [states[i::WORKERS] for i in range(WORKERS)]
    context = multiprocessing.get_context("spawn")  # the caller may run ROS threads: no fork
    with concurrent.futures.ProcessPoolExecutor(WORKERS, mp_context=context) as pool:
        rendered = list(pool.map(_render_chunk, chunks))
    writer = imageio_ffmpeg.write_frames(
        str(out), (WIDTH, HEIGHT), fps=fps, codec="libx264", pix_fmt_in="rgb24", quality=7
    )
    writer.send(None)
    height, width = inset.image.shape[:2]
    for index, state in enumerate(states):
        frame = rendered[index % WORKERS][index // WORKERS].copy()
        frame[4 : 4 + height, 4 : 4 + width] = inset.at(state.t)
        writer.send(np.ascontiguousarray(frame).tobytes())
    writer.close()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run_dir", type=Path, help="a run's folder (with bag/ and timeseries.csv)")
    parser.add_argument("--out", type=Path, default=None, help="default RUN_DIR/video.mp4")
    options = parser.parse_args(argv)
    started = time.monotonic()
    out = render(options.run_dir, options.out)
    print(f"video: {out} ({time.monotonic() - started:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
