"""What a viewer shows of a recorded run: every TF frame of the robot, drawn from the bag.

    python -m amos_experiment.frames_figure RUN_DIR [--out FILE] [--times T1,T2,...]

Reads the run's rosbag2 ``bag/`` as RViz or Foxglove would (``/tf_static`` once, ``/tf`` per
tick, and ``sim/predator_marker``), chains the transforms from ``odom`` to every link, and
draws the links (each joint a segment parent -> child) seen from above at a few instants, and
from the side at the last one, with the body's path and the speaker. docs/visualisation.md
shows the figure of the default run.
"""

from __future__ import annotations

import argparse
import bisect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from amos_common.names import Frames
from amos_description.frames import Transform, poses_in
from amos_recorder.bag import BAG_FOLDER

#: A frame in its parent: (parent, translation, xyzw rotation).
Edge = tuple[str, tuple[float, float, float], tuple[float, float, float, float]]


@dataclass
class RecordedFrames:
    """The bag's transforms: the static edges, and the moving ones tick by tick."""

    static: dict[str, Edge]
    times: list[float]
    moving: list[dict[str, Edge]]
    speaker: dict[float, tuple[float, float, float]]

    def at(self, t: float) -> dict[str, Edge]:
        """Every edge of the tick at or just before ``t`` (the first tick before the first)."""
        index = max(0, bisect.bisect_right(self.times, t) - 1)
        return {**self.static, **self.moving[index]}


def read_frames(run_dir: Path) -> RecordedFrames:
    """The transforms and the speaker's position recorded in ``run_dir``'s bag."""
    from rosbags.highlevel import AnyReader

    static: dict[str, Edge] = {}
    by_time: dict[float, dict[str, Edge]] = {}
    speaker: dict[float, tuple[float, float, float]] = {}
    with AnyReader([run_dir / BAG_FOLDER]) as reader:
        wanted = [
            c
            for c in reader.connections
            if c.topic in ("/tf", "/tf_static") or c.topic.endswith("sim/predator_marker")
        ]
        for connection, _, data in reader.messages(connections=wanted):
            message = reader.deserialize(data, connection.msgtype)
            if connection.topic.endswith("predator_marker"):
                p, stamp = message.pose.position, message.header.stamp
                speaker[stamp.sec + stamp.nanosec * 1e-9] = (p.x, p.y, p.z)
                continue
            for transform in message.transforms:
                t, r = transform.transform.translation, transform.transform.rotation
                edge = (transform.header.frame_id, (t.x, t.y, t.z), (r.x, r.y, r.z, r.w))
                if connection.topic == "/tf_static":
                    static[transform.child_frame_id] = edge
                else:
                    stamp = transform.header.stamp
                    tick = round(stamp.sec + stamp.nanosec * 1e-9, 6)
                    by_time.setdefault(tick, {})[transform.child_frame_id] = edge
    if not by_time:
        raise ValueError(f"{run_dir / BAG_FOLDER} holds no /tf")
    times = sorted(by_time)
    # As a viewer's TF buffer: each frame keeps its newest transform until a newer one comes
    # (odom -> base_link and the links arrive in separate messages, from two publishers).
    moving, newest = [], {}
    for tick in times:
        newest = {**newest, **by_time[tick]}
        moving.append(newest)
    return RecordedFrames(static, times, moving, speaker)


def positions_in(edges: Mapping[str, Edge], root: str = Frames.ODOM) -> dict[str, np.ndarray]:
    """Every frame's origin in ``root``, by chaining parent -> child transforms."""
    transforms = [Transform(parent, child, v, q) for child, (parent, v, q) in edges.items()]
    return {frame: pose[0] for frame, pose in poses_in(transforms, root).items()}


#: Half the width of the close-up panels around base_link (m).
CLOSE_UP_M = 0.45


def _links(axes, edges: Mapping[str, Edge], where: Mapping[str, np.ndarray], dims, **style):
    """Each joint a segment from its parent's origin to its child's (odom -> base_link left
    out: that is the path)."""
    for child, (parent, _, _) in edges.items():
        if parent == Frames.ODOM:
            continue
        a, b = where[parent], where[child]
        axes.plot([a[dims[0]], b[dims[0]]], [a[dims[1]], b[dims[1]]], **style)


def draw(frames: RecordedFrames, times: Sequence[float], out: Path) -> Path:
    """The figure: the run from above with the robot at ``times``, and close-ups of the robot
    from above and from the side at the last of them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (overview, above, side) = plt.subplots(
        1, 3, figsize=(12, 4.2), width_ratios=(2.2, 1, 1)
    )
    path = np.array([positions_in(frames.at(t))[Frames.BASE] for t in frames.times])
    overview.plot(path[:, 0], path[:, 1], color="0.6", lw=1, label="base_link's path")
    speakers = [frames.speaker[s] for s in sorted(frames.speaker) if s <= times[-1]]
    if speakers:
        xy = np.array(speakers)[:, :2].T
        overview.plot(*xy, ":", color="tab:red", lw=1, label="the speaker's path")
    for k, t in enumerate(times):
        edges = frames.at(t)
        where = positions_in(edges)
        colour = plt.cm.viridis(k / max(1, len(times) - 1))
        _links(overview, edges, where, (0, 1), color=colour, lw=1.0)
        label_at = where[Frames.BASE][:2] + np.array([0.0, 0.25])
        overview.annotate(f"{t:.0f} s", label_at, fontsize=8)
    overview.set(xlabel="x in odom (m)", ylabel="y in odom (m)", title="the run, from above")
    overview.set_aspect("equal", adjustable="datalim")
    overview.legend(fontsize=8, loc="lower right")
    last = frames.at(times[-1])
    where = positions_in(last)
    centre = where[Frames.BASE]
    for axes, dims, title in ((above, (0, 1), "above"), (side, (0, 2), "the side")):
        _links(axes, last, where, dims, color="tab:blue", lw=1.4)
        points = np.array(list(where.values()))
        axes.plot(points[:, dims[0]], points[:, dims[1]], ".", color="k", ms=3)
        axes.set_xlim(centre[dims[0]] - CLOSE_UP_M, centre[dims[0]] + CLOSE_UP_M)
        low = centre[dims[1]] - CLOSE_UP_M if dims[1] == 1 else -0.05
        axes.set_ylim(low, low + 2 * CLOSE_UP_M)
        axes.set_aspect("equal")
        axes.set(title=f"every frame from {title}, {times[-1]:.0f} s", xlabel="x (m)")
    above.set_ylabel("y (m)")
    side.set_ylabel("z (m)")
    side.axhline(0.0, color="0.5", lw=0.8)
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    plt.close(figure)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="default: RUN_DIR/frames.png")
    parser.add_argument("--times", default="", help="instants to draw (s), default four")
    options = parser.parse_args(argv)
    frames = read_frames(options.run_dir)
    if options.times:
        times = [float(t) for t in options.times.split(",")]
    else:
        times = list(np.linspace(frames.times[0], frames.times[-1], 4))
    out = draw(frames, times, options.out or options.run_dir / "frames.png")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
