"""The whole graph through the predator scenario: it learns, then escapes on the sound alone."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from amos_common.names import Topics
from amos_experiment.experiment import ExperimentConfig, run
from amos_recorder.bag import BAG_FOLDER
from amos_testing import ROOT

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def assert_learns_then_escapes(metrics: dict, mu: float, caught: int) -> None:
    attacks = metrics["attacks"]
    for attack in attacks[:caught]:
        assert attack["us_onsets"] == 1, attacks
        assert not attack["cs_escape"]
    assert [a["rho1_after"] for a in attacks[:caught]] == pytest.approx(
        [mu * (k + 1) for k in range(caught)], abs=1e-5
    )
    learned = attacks[caught]
    assert learned["cs_escape"] and learned["us_onsets"] == 0, attacks
    # The predator never again reached IR7 range, and rho1 stopped changing.
    assert learned["min_distance_m"] > 0.35
    assert learned["rho1_after"] == pytest.approx(attacks[caught - 1]["rho1_after"])
    assert metrics["attacks_to_learn"] == caught + 1


def test_whole_graph_in_one_process_learns_within_three_attacks(tmp_path: Path) -> None:
    config = ExperimentConfig(attacks=3, mu=0.35, namespace=f"/exp_{tmp_path.name}")
    result = run(config, tmp_path, in_process=True, out=lambda _: None)
    assert_learns_then_escapes(result.metrics, mu=0.35, caught=2)
    assert result.metrics["speed_fast_m_s"] > 2 * result.metrics["speed_normal_m_s"]
    for name in ("figure.png", "metrics.json", "timeseries.csv", "bag/metadata.yaml"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "metrics.json").read_text()) == result.metrics
    assert_bag_holds_every_topic(tmp_path / "bag", result)
    assert_video_shows_the_run(tmp_path)
    assert_frames_place_the_robot_on_the_ground_along_its_path(tmp_path)


def assert_frames_place_the_robot_on_the_ground_along_its_path(run_dir: Path) -> None:
    """The TF a viewer reads from the bag, chained from odom: base_link where sim/odom says it
    is, every frame within the robot's reach of it, the lowest frame (a foot's) a few cm above
    the ground all along, and the drawn figure written."""
    from amos_experiment import frames_figure
    from amos_experiment.video import frame_states

    frames = frames_figure.read_frames(run_dir)
    states = {round(s.t, 6): s for s in frame_states(run_dir)}
    checked = 0
    for t, state in states.items():
        where = frames_figure.positions_in(frames.at(t))
        assert where["base_link"] == pytest.approx(state.position, abs=1e-6), t
        robot = {name: p for name, p in where.items() if name != "odom"}
        spread = [np.linalg.norm((p - where["base_link"])[:2]) for p in robot.values()]
        assert max(spread) < 0.5, t  # AMOS is about 0.6 m long, tail included
        # Measured 0.060-0.065 m over the default run: a foot's frame sits above its contact
        # point; a chain that lost a transform lands far off (or at the origin).
        assert 0.04 < min(p[2] for p in robot.values()) < 0.08, t
        checked += 1
    assert checked >= 10
    out = frames_figure.draw(frames, [frames.times[0], frames.times[-1]], run_dir / "frames.png")
    assert out.stat().st_size > 10_000


def test_a_stop_signal_mid_run_stops_it_between_spins_and_keeps_what_was_recorded(
    tmp_path: Path,
) -> None:
    """main()'s SIGINT/SIGTERM handlers only record the signal; run() acts on it between two
    spins. Here the "signal" comes with the progress line that reports the first approach."""
    import signal

    from amos_experiment.experiment import StopRequestedError

    progress: list[str] = []
    config = ExperimentConfig(attacks=3, mu=0.35, namespace=f"/exp_{tmp_path.name}")
    with pytest.raises(StopRequestedError, match="SIGTERM"):
        run(
            config,
            tmp_path,
            in_process=True,
            out=progress.append,
            stop_signal=lambda: signal.SIGTERM if "(approach)" in "".join(progress) else None,
        )
    rows = (tmp_path / "timeseries.csv").read_text().splitlines()
    # Header plus the ticks up to the stop: past the 3 s wait before the first attack (42 ticks
    # at 14 Hz), and far fewer than 3 attacks' worth (about 1,300).
    assert 42 < len(rows) < 300, len(rows)
    assert (tmp_path / "bag" / "metadata.yaml").stat().st_size > 0  # the recording was closed


def test_main_exits_130_when_the_signal_lands_inside_rclpy_native_code(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    """The failure this guards against, seen in CI: SIGINT arrived while rclpy's C++ was
    deserializing a JointState; pybind11 turned the exception the handler raised into a
    TypeError, and the stop became a crash with a traceback. The stand-in for run() does what
    pybind11 does with any exception raised under it."""
    import os
    import signal

    from amos_experiment import run_experiment

    def run_with_a_signal_inside_native_code(config, out_dir, *, stop_signal=lambda: None, **_):
        try:
            os.kill(os.getpid(), signal.SIGINT)  # handled before os.kill returns
        except BaseException as error:
            raise TypeError("Unable to convert function return value") from error
        run_experiment.check_stop(stop_signal)  # the next spin
        raise AssertionError("the stop was not seen")

    monkeypatch.setattr(run_experiment, "run", run_with_a_signal_inside_native_code)
    assert run_experiment.main(["--out", str(tmp_path)]) == 130
    assert "SIGINT: stopped" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def assert_video_shows_the_run(run_dir: Path) -> None:
    """video.mp4 from the bag: one frame per 1/FPS s of the run, the predator red while its
    sound is on and nowhere red before the first attack."""
    import imageio_ffmpeg
    import numpy as np
    from amos_experiment import video

    path = video.render(run_dir)
    states = video.frame_states(run_dir)
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (video.WIDTH, video.HEIGHT)
    frames = [np.frombuffer(f, np.uint8).reshape(video.HEIGHT, video.WIDTH, 3) for f in reader]
    assert len(frames) == len(states)

    def red_pixels(frame: np.ndarray) -> int:
        r, g, b = (frame[..., i].astype(int) for i in range(3))
        red = (r > 150) & (g < 90) & (b < 90)
        red[: video.INSET_PX[1] + 8, : video.INSET_PX[0] + 8] = False  # the inset's red rho1
        return int(np.sum(red))

    waiting = next(i for i, s in enumerate(states) if s.t > 1.0)  # first attack at 3 s
    sounding = next(i for i, s in enumerate(states) if s.sound_on and s.t > 4.0)
    # Measured: 1 red pixel before the first attack (the orange legs through the encoder),
    # several hundred while the speaker sounds close behind the robot.
    assert red_pixels(frames[waiting]) < 10, red_pixels(frames[waiting])
    assert red_pixels(frames[sounding]) > 100, red_pixels(frames[sounding])


def assert_bag_holds_every_topic(bag: Path, result) -> None:
    """The rosbag2 bag, read with mcap-ros2-support (not the library that wrote it): every
    topic of the graph each tick, TF and the robot description for a viewer (recorded live
    from the state publisher and the simulator), the QoS."""
    import yaml
    from amos_common.names import Frames, Topics
    from amos_recorder.recorder_node import RECORDED_TOPICS
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (mcap_file,) = bag.glob("*.mcap")
    counts: dict[str, int] = {}
    rho1_values, odom, tf, static, description, markers = set(), [], [], [], [], []
    clock_lag_ns = set()
    with open(mcap_file, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            topic = channel.topic
            counts[topic] = counts.get(topic, 0) + 1
            if topic == Topics.CLOCK:
                tick_ns = decoded.clock.sec * 1_000_000_000 + decoded.clock.nanosec
                clock_lag_ns.add(tick_ns - message.log_time)
            elif topic.endswith("learning/rho1"):
                rho1_values.add(round(decoded.data, 6))
            elif topic.endswith(Topics.ODOM):
                odom.append(decoded)
            elif topic == Topics.TF:
                tf.extend(decoded.transforms)
            elif topic == Topics.TF_STATIC:
                static.extend(decoded.transforms)
            elif topic.endswith(Topics.ROBOT_DESCRIPTION):
                description.append(decoded.data)
            elif topic.endswith(Topics.PREDATOR_MARKER):
                markers.append(decoded)
    assert len(counts) == len(RECORDED_TOPICS)
    ticks = len(result.columns["t"])
    assert counts[Topics.CLOCK] >= ticks - 1 and len(odom) >= ticks - 1
    # Each message is logged at the sim time of its tick: /clock at the time it carries.
    assert clock_lag_ns == {0}, sorted(clock_lag_ns)[:5]
    # The same data as the analysis: rho1 took the values of timeseries.csv's column.
    assert rho1_values == {round(v, 6) for v in result.columns["rho1"]}
    # TF: odom -> base_link where the odometry says, every link from joint_states.
    last = odom[-1]

    def stamp(message) -> tuple[int, int]:
        return (message.header.stamp.sec, message.header.stamp.nanosec)

    base = [t for t in tf if t.child_frame_id == Frames.BASE and stamp(t) == stamp(last)]
    assert base and base[-1].header.frame_id == Frames.ODOM == last.header.frame_id
    assert base[-1].transform.translation.x == last.pose.pose.position.x
    assert {t.child_frame_id for t in tf} >= {"body_rear", "tail", "foot_R1", "foot_L3"}
    assert {(t.header.frame_id, t.child_frame_id) for t in static} >= {(Frames.BASE, "body_front")}
    assert len(description) == 1 and '<link name="base_link"' in description[0]
    assert markers and markers[-1].header.frame_id == Frames.ODOM
    # Offered QoS in metadata.yaml: rho1, /tf_static and the description stay latched on replay.
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    durability = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]["durability"]
        for t in metadata["topics_with_message_count"]
    }
    latched = {name for name, kind in durability.items() if kind == "transient_local"}
    rho1_topic = next(name for name in durability if name.endswith("learning/rho1"))
    description_topic = next(n for n in durability if n.endswith(Topics.ROBOT_DESCRIPTION))
    assert latched == {rho1_topic, Topics.TF_STATIC, description_topic}


def test_nodes_as_processes_through_ros2run_learn_in_one_trial_with_mu_1(tmp_path: Path) -> None:
    config = ExperimentConfig(
        attacks=2,
        mu=1.0,
        namespace=f"/exp_{tmp_path.name}",
        launcher=(str(ROOT / "scripts" / "ros2run.sh"),),
    )
    result = run(config, tmp_path, out=lambda _: None)
    assert_learns_then_escapes(result.metrics, mu=1.0, caught=1)
    for log in tmp_path.glob("*_node.log"):
        assert "Traceback" not in log.read_text(), log


def test_paper_profile_is_caught_in_every_attack_while_it_learns(tmp_path: Path) -> None:
    """docs/experiment.md: with the printed equations the escape fails while it is learned:
    v = 0.35 puts the CPG near its dead zone, 0.70 walks backwards, 1.05 barely swings the TC
    joints; so attacks 1 to 4 are all caught, each adding mu (docs/model.md §4)."""
    config = ExperimentConfig(profile="paper", attacks=4, namespace=f"/paper_{tmp_path.name}")
    result = run(config, tmp_path, in_process=True, out=lambda _: None)
    attacks = result.metrics["attacks"]
    v = np.asarray(result.columns["v"])
    speed = np.asarray(result.columns["forward_speed"])
    # While the sound alone drives v = rho1 (measured means: 0.0006 and -0.038 m/s, seed 0):
    assert abs(speed[np.isclose(v, 0.35, atol=1e-4)].mean()) < 0.01  # frozen near the dead zone
    assert speed[np.isclose(v, 0.70, atol=1e-4)].mean() < -0.01  # rotation reversed: backwards
    assert [a["us_onsets"] for a in attacks] == [1, 1, 1, 1]
    assert not any(a["cs_escape"] for a in attacks)
    assert [a["rho1_after"] for a in attacks] == pytest.approx([0.35, 0.70, 1.05, 1.40], abs=1e-5)


def test_main_links_results_latest_and_a_rerun_keeps_the_earlier_weight(tmp_path: Path) -> None:
    from amos_experiment import run_experiment

    root = tmp_path / "results"
    common = ["--attacks", "1", "--in-process", "--namespace", f"/main_{tmp_path.name}"]
    assert run_experiment.main([*common, "--results-root", str(root)]) == 0
    latest = root / "latest"
    assert latest.is_symlink() and (latest / "metrics.json").is_file()
    run_dir = latest.resolve()
    learned = json.loads((run_dir / "rho1.json").read_text())["rho1"]
    assert learned == pytest.approx(0.35)  # caught once
    # A rerun into the same folder starts untrained and keeps the earlier weight aside.
    assert run_experiment.main([*common, "--out", str(run_dir)]) == 0
    previous = json.loads((run_dir / "rho1.previous.json").read_text())["rho1"]
    assert previous == pytest.approx(learned)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["attacks"][0]["rho1_after"] == pytest.approx(0.35)  # from 0, not from 0.35


def test_compare_runs_both_profiles_into_their_own_folders_and_one_figure(tmp_path: Path) -> None:
    from amos_experiment import run_experiment

    out = tmp_path / "compare"
    args = ["--compare", "--attacks", "1", "--in-process", "--out", str(out)]
    assert run_experiment.main([*args, "--namespace", f"/compare_{tmp_path.name}"]) == 0
    for profile in ("escape", "paper"):
        assert json.loads((out / profile / "metrics.json").read_text())["profile"] == profile
        assert (out / profile / "figure.png").stat().st_size > 10_000
    assert (out / "figure.png").stat().st_size > (out / "escape" / "figure.png").stat().st_size


def test_a_robot_a_little_slower_than_the_predator_is_still_reached_and_learns(
    tmp_path: Path,
) -> None:
    # mu = 0.45: after attack 1 the sound drives v = 0.45, about 0.125 m/s, a little slower than
    # the 0.14 m/s predator. The pursuit rule (default) keeps the predator coming until it is
    # close: a second paired US, rho1 = 0.90, and the sound alone escapes from attack 3.
    config = ExperimentConfig(attacks=3, mu=0.45, namespace=f"/exp_{tmp_path.name}")
    result = run(config, tmp_path, in_process=True, out=lambda _: None)
    assert_learns_then_escapes(result.metrics, mu=0.45, caught=2)
    assert result.metrics["attack_end"] == "pursuit"
    assert result.metrics["ticks_missing"] == 0


def test_the_old_give_up_rule_stalls_learning_below_the_escape_threshold(tmp_path: Path) -> None:
    # The same robot under the give_up rule: in attack 2 the predator closes in at about
    # 0.015 m/s and gives up after max_attack_s (40 s), before it is close enough for the US
    # (IR7 reaches the preprocessing's on-threshold 0.42 only within 0.20 m): no US, and rho1
    # stays where it was (the learning trap).
    config = ExperimentConfig(
        attacks=2,
        mu=0.45,
        namespace=f"/exp_{tmp_path.name}",
        bridge_parameters={"scenario.attack_end": "give_up"},
    )
    result = run(config, tmp_path, in_process=True, out=lambda _: None)
    first, second = result.metrics["attacks"]
    assert first["us_onsets"] == 1 and first["rho1_after"] == pytest.approx(0.45, abs=1e-5)
    assert second["us_onsets"] == 0 and not second["cs_escape"]
    assert second["ended_by"] == "timeout"
    assert second["min_distance_m"] > 0.25  # measured: 0.31 m at the give-up
    assert second["rho1_after"] == pytest.approx(0.45, abs=1e-5)


WALL_CLOCK_FIELDS = ("wall_time_s", "realtime_factor")


#: What the controller sends, topic by topic (relative to the graph's namespace).
CONTROLLER_OUTPUTS = (Topics.CS, Topics.US, Topics.RHO1, Topics.V, Topics.JOINT_COMMANDS)


def controller_messages(out_dir: Path, namespace: str) -> dict[str, list[bytes]]:
    """Every message of CONTROLLER_OUTPUTS in the run's bag, in the order recorded, as bytes."""
    from rosbags.highlevel import AnyReader

    found: dict[str, list[bytes]] = {topic: [] for topic in CONTROLLER_OUTPUTS}
    with AnyReader([out_dir / BAG_FOLDER]) as reader:
        for connection, _stamp, raw in reader.messages():
            topic = connection.topic.removeprefix(f"{namespace}/")
            if topic in found:
                found[topic].append(bytes(raw))
    return found


def test_the_composed_controller_gives_the_results_of_the_four_processes(tmp_path: Path) -> None:
    """``--composed`` (preprocess, ico and cpg in one amos_controller process): every message the
    controller sends, byte for byte and in order, and the same metrics but for the wall-clock
    fields. The messages, not timeseries.csv: the recorder files a Float32 (no stamp) into the
    row open when it arrives, and one that came after the next tick's /clock made the two
    tables differ in one cell (us, one row late) with every message the same (CI-like run,
    2026-12-21; docs/reliability.md, Known limits)."""
    results, namespaces = {}, {}
    for composed in (False, True):
        namespaces[composed] = f"/composed_{composed}_{tmp_path.name}"
        config = ExperimentConfig(
            attacks=3,
            composed=composed,
            namespace=namespaces[composed],
            launcher=(str(ROOT / "scripts" / "ros2run.sh"),),
        )
        results[composed] = run(config, tmp_path / str(composed), out=lambda _: None)
    logs = {k: sorted(p.name for p in (tmp_path / str(k)).glob("*.log")) for k in results}
    assert logs[True] == ["amos_controller.log", "sim_bridge_node.log"], logs
    composed = results[True]
    sent = {k: controller_messages(results[k].out_dir, namespaces[k]) for k in results}
    assert all(len(sent[False][t]) > 400 for t in CONTROLLER_OUTPUTS), sent[False].keys()
    for topic in CONTROLLER_OUTPUTS:
        assert sent[True][topic] == sent[False][topic], topic
    without_wall = [
        {k: v for k, v in r.metrics.items() if k not in WALL_CLOCK_FIELDS} for r in results.values()
    ]
    assert without_wall[0] == without_wall[1]
    assert_learns_then_escapes(composed.metrics, mu=0.35, caught=2)
