"""The studies of docs/science.md: each a sweep (amos_studies.sweep) and its figure and table.

    ./scripts/sweep.sh --science --out DIR [--docs docs] [--only NAME,...] [--jobs 2]
        [--scheduler ADDRESS]

Runs every study not done yet in ``DIR/<study>/`` (resumable, like any sweep), draws the
figures into ``DOCS/science/`` and rewrites the generated blocks of ``DOCS/science.md`` and of
the README (between ``<!-- science:NAME -->`` and ``<!-- /science:NAME -->``). Without
``--docs`` the figures and tables go to DIR only.

The scenario of every study but ``seeds`` has the "hand-moved speaker" jitter (HAND_JITTER):
in the paper a person moved the speakers by hand, so no two attacks are alike. Its spread is
what the statistics over seeds measure; ``seeds`` shows that without it there is none.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from amos_common.names import TICK_RATE_HZ

from amos_studies.sweep import Grid, number_or_inf, run_sweep, spread
from amos_studies.sweep_plots import spread_bars

#: Seeds of every study: 20 per grid point.
SEEDS = list(range(100, 120))
#: The hand-moved speaker: each attack's start distance 1.0 +- 0.1 m, approach speed +-10 %,
#: pause 4 +- 2 s, all drawn from the run's seed.
HAND_JITTER: tuple[tuple[str, str, Any], ...] = (
    ("sim_bridge_node", "scenario.start_distance_jitter_m", 0.1),
    ("sim_bridge_node", "scenario.approach_speed_jitter", 0.1),
    ("sim_bridge_node", "scenario.pause_jitter_s", 2.0),
)
MU_VALUES = [0.25, 0.35, 0.45, 0.7, 1.0]
SPEED_VALUES = [0.12, 0.14, 0.16]
TRAP_MU = [0.25, 0.35, 0.45]
CONTROL_PROTOCOLS = ["delay", "trace", "backward", "unpaired", "cs_only", "us_only", "other_tone"]
#: The protocols whose timing a filter could change (the others give rho1 no US onset with the
#: CS, or no CS, under any filter).
TIMED_PROTOCOLS = ["delay", "trace", "backward", "unpaired"]
#: The sound stops as the speaker reaches half IR7's range, about when the US switches on: a
#: trace the preprocessing's prolongation (0.93 s) still bridges (within the window).
CONTROL_TRACE_GAP_S = 0.0
DURATIONS_S = [4.0, 7.0, 8.0, 9.0, 10.0, 12.0]
#: The learned weight the extinction runs start from: the default run's after two attacks.
EXTINCTION_RHO1 = 0.7
#: Learner outputs at which the gait's speed is measured for the ceil(v*/mu) prediction.
PREDICTION_VS = [round(0.1 * k, 1) for k in range(11)]
FILTERS = ["none", "resonator"]
#: What fixes each control's rho1 (docs/science.md, "What is set by the design"). "By
#: construction": the rule cannot change rho1 there, whatever the robot does (no US, no CS, or,
#: unfiltered, the CS off at every US onset): the rows check the pipeline and are not findings.
#: The resonator's rows and the trace's are measured: they depend on timing.
CONTROL_KINDS = {
    ("delay", "none"): "by construction: both attacks caught with the CS on, μ each",
    ("trace", "none"): "timing: the sound ends inside the CS's 0.93 s prolongation",
    ("backward", "none"): "by construction: the CS is off at the US onset",
    ("unpaired", "none"): "by construction: the CS is off at the US onset",
    ("cs_only", "none"): "by construction: no US",
    ("us_only", "none"): "by construction: no CS",
    ("other_tone", "none"): "by construction: no CS (AW passes 1 kHz at ≤ 0.095)",
}
#: The same for the resonator's rows.
FILTERED_KIND = "measured: the filter's timing"
#: What fixes attacks-to-learn (the key table): mu against the predator's and the gait's speeds.
DESIGN_SET = "set by the design: μ against the speeds (any spread: the hand's jitter)"


@dataclass
class Context:
    out: Path
    jobs: int
    scheduler: str | None
    figures: Path
    say: Callable[[str], None] = print

    def sweep(self, name: str, grid: Grid, jobs: int | None = None) -> list[dict[str, Any]]:
        return run_sweep(
            grid, self.out / name, jobs=jobs or self.jobs, scheduler=self.scheduler, out=self.say
        )


# --- helpers ------------------------------------------------------------------------------


def _floats(text: str) -> list[float | None]:
    return [None if item in ("", "None") else float(item) for item in str(text).split(";")]


def _attacks_to_learn(row: dict[str, Any]) -> float:
    return number_or_inf(row.get("attacks_to_learn"))


def _fmt(stats: dict[str, float], digits: int = 0, limit: int | None = None) -> str:
    def one(value: float) -> str:
        if not math.isfinite(value):
            return f"> {limit}" if limit else "never"
        return f"{value:.{digits}f}"

    if stats["low"] == stats["high"]:
        return f"{one(stats['median'])} (all seeds)"
    return f"{one(stats['median'])} [{one(stats['low'])}, {one(stats['high'])}]"


def _ok(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [row for row in rows if row["status"] == "ok"]


def _select(rows: Sequence[dict[str, Any]], **values: Any) -> list[dict[str, Any]]:
    return [r for r in _ok(rows) if all(str(r.get(k)) == str(v) for k, v in values.items())]


def _failures(rows: Sequence[dict[str, Any]]) -> str:
    failed = [r for r in rows if r["status"] != "ok"]
    return f" {len(failed)} of {len(rows)} runs failed and are left out." if failed else ""


def _sound_to_us(row: dict[str, Any]) -> float:
    """Attack 1's US onset after the end of its sound (s); negative when the sound was still
    playing then (its onset-to-US time minus its duration)."""
    gap = _floats(row["per_attack.sound_offset_to_us_s"])[0]
    if gap is not None:
        return gap
    duration = float(row.get("sound_duration") or 0.0)
    onset = _floats(row["per_attack.sound_onset_to_us_s"])[0]
    return onset - duration if onset is not None and duration > 0 else -math.inf


def _save(figure: Any, path: Path) -> None:
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


# --- the learning window (the pure module) --------------------------------------------------


def study_window(ctx: Context) -> dict[str, str]:
    from amos_learning.filters import DEFAULT_FILTER_HZ, DEFAULT_FILTER_Q
    from amos_learning.ico import DEFAULT_MU
    from amos_learning.window import learning_window

    intervals = np.arange(-5.0, 15.0 + 1e-9, 1 / TICK_RATE_HZ)
    shapes = [("CS a 1 s pulse", 1.0), ("CS on until the US ends (delay)", None)]
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    lines = []
    for axis, (title, cs_duration) in zip(axes, shapes):
        for kind in FILTERS:
            window = learning_window(intervals, kind, cs_duration_s=cs_duration, us_duration_s=2.0)
            axis.plot(
                intervals,
                window,
                label=kind,
                drawstyle="steps-post" if kind == "none" else "default",
            )
            positive = intervals[window > 0.05 * DEFAULT_MU]
            peak = int(np.argmax(window))
            lines.append(
                f"| {title} | {kind} | {window[peak]:.3f} at T = {intervals[peak]:.2f} s | "
                + (
                    f"{positive.min():.2f} … {positive.max():.2f} s"
                    + (
                        " (to the end of the range)"
                        if positive.max() >= intervals[-1] - 1e-6
                        else ""
                    )
                    if positive.size
                    else "none"
                )
                + f" | {window[intervals < -0.5].max():.4f} |"
            )
        axis.set_title(title, fontsize=9)
        axis.set_xlabel("T = US onset − CS onset (s)")
        axis.axvline(0, color="grey", linewidth=0.6)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("Δρ1 from one pairing")
    axes[-1].legend(title="input_filter", fontsize=8)
    figure.suptitle(
        f"learning window, μ = {DEFAULT_MU}, US a 2 s pulse; resonator f = {DEFAULT_FILTER_HZ} Hz, "
        f"Q = {DEFAULT_FILTER_Q}, 14 Hz tick",
        fontsize=9,
    )
    _save(figure, ctx.figures / "window.png")
    table = (
        "| CS | input_filter | largest Δρ1 | T with Δρ1 > 5 % of μ | largest Δρ1 for T < −0.5 s |\n"
        "|---|---|---|---|---|\n" + "\n".join(lines)
    )
    return {"window": table}


# --- statistics over seeds without jitter ---------------------------------------------------


def study_seeds(ctx: Context) -> dict[str, str]:
    rows = ctx.sweep("seeds", Grid(seeds=SEEDS, attacks=3))
    ok = _ok(rows)
    learn = spread(_attacks_to_learn(r) for r in ok)
    leads = spread(_floats(r["per_attack.escape_lead_s"])[2] or math.nan for r in ok)
    closest = spread(_floats(r["per_attack.min_distance_m"])[0] or math.nan for r in ok)
    rho1 = [tuple(_floats(r["per_attack.rho1_after"])) for r in ok]
    table = (
        "| figure (20 seeds, 100–119, no jitter) | median [central 95 %] |\n|---|---|\n"
        f"| attacks to learn | {_fmt(learn)} |\n"
        f"| ρ1 after attacks 1, 2, 3 | {', '.join(f'{v:.2f}' for v in rho1[0])}"
        f"{' (all seeds)' if len(set(rho1)) == 1 else ' (differs between seeds)'} |\n"
        f"| escape lead in attack 3 (s) | {_fmt(leads, 3)} |\n"
        f"| closest approach in attack 1 (m) | {_fmt(closest, 4)} |"
    )
    return {"seeds": table + "\n\n" + _failures(rows).strip()}


# --- attacks to learn against mu and the approach speed ---------------------------------------


def gait_speeds() -> list[tuple[float, float]]:
    """(v, forward speed m/s) of the escape profile's gait at each of PREDICTION_VS."""
    from amos_studies.gait_check import measure_gait

    return [(v, measure_gait(v).speed_m_s) for v in PREDICTION_VS]


def v_star(speed_m_s: float, speeds: Sequence[tuple[float, float]]) -> float:
    """The learner output at which the robot walks as fast as a predator of ``speed_m_s``
    (linear between the measured points; inf when even v = 1 is slower)."""
    vs = np.array([v for v, _ in speeds])
    walked = np.maximum.accumulate(np.array([s for _, s in speeds]))
    if speed_m_s > walked[-1]:
        return math.inf
    if speed_m_s <= walked[0]:
        return 0.0
    return float(np.interp(speed_m_s, walked, vs))


def predicted_attacks(mu: float, vstar: float) -> float:
    """ceil(v*/mu) paired attacks, then the escape: attacks-to-learn = ceil(v*/mu) + 1."""
    if not math.isfinite(vstar):
        return math.inf
    return math.ceil(vstar / mu - 1e-9) + 1


def _mu_speed_grid() -> Grid:
    return Grid(
        dimensions={"mu": MU_VALUES, "approach_speed": SPEED_VALUES},
        seeds=SEEDS,
        attacks=8,
        fixed=HAND_JITTER,
        stop_when_learned=True,
    )


def _cached_gait_speeds(ctx: Context) -> list[tuple[float, float]]:
    """The gait's speed at each v (gait_speeds), measured once per output folder."""
    cache = ctx.out / "mu_speed" / "gait_speeds.json"
    if cache.exists():
        return [tuple(p) for p in json.loads(cache.read_text())]
    speeds = gait_speeds()
    cache.write_text(json.dumps(speeds) + "\n")
    return speeds


def _mu_speed_panel(
    axis: Any,
    speed: float,
    speeds: list[tuple[float, float]],
    rows: list[dict[str, Any]],
    mus: np.ndarray,
    cells: dict[tuple[float, float], str],
) -> None:
    """One predator speed's panel: the prediction, each μ's runs and their spread; the table's
    cells of that speed go into ``cells``."""
    nominal = v_star(speed, speeds)
    band = [v_star(speed * f, speeds) for f in (0.9, 1.1)]
    axis.step(
        mus,
        [predicted_attacks(m, nominal) for m in mus],
        where="mid",
        color="black",
        linewidth=1,
        label="ceil(v*/μ) + 1",
    )
    axis.fill_between(
        mus,
        [predicted_attacks(m, band[0]) for m in mus],
        [min(predicted_attacks(m, band[1]), 9) for m in mus],
        step="mid",
        color="grey",
        alpha=0.2,
        label="the same for the speed ± 10 %",
    )
    stats = []
    for mu in MU_VALUES:
        members = _select(rows, mu=mu, approach_speed=speed)
        values = [_attacks_to_learn(r) for r in members]
        s = spread(values)
        stats.append(s)
        finite = [v for v in values if math.isfinite(v)]
        offsets = np.linspace(-0.012, 0.012, len(finite)) if finite else []
        axis.scatter(mu + np.asarray(offsets), finite, s=6, color="tab:blue", alpha=0.35)
        never = len(values) - len(finite)
        note = f", {never} never in 8" if never else ""
        cells[(mu, speed)] = (
            f"{_fmt(s, limit=8)}{note} (pred. {predicted_attacks(mu, nominal):.0f})"
        )
    finite_stats = [(m, s) for m, s in zip(MU_VALUES, stats) if math.isfinite(s["median"])]
    axis.errorbar(
        [m for m, _ in finite_stats],
        [s["median"] for _, s in finite_stats],
        yerr=[
            [s["median"] - s["low"] for _, s in finite_stats],
            [min(s["high"], 9) - s["median"] for _, s in finite_stats],
        ],
        marker="o",
        color="tab:red",
        capsize=3,
        linestyle="none",
        label="median, central 95 %",
    )
    axis.set_title(f"predator {speed} m/s ± 10 %", fontsize=9)
    axis.set_xlabel("μ")
    axis.set_ylim(0.5, 9.5)
    axis.grid(alpha=0.3)


def study_mu_speed(ctx: Context) -> dict[str, str]:
    rows = ctx.sweep("mu_speed", _mu_speed_grid())
    speeds = _cached_gait_speeds(ctx)
    figure, axes = plt.subplots(
        1, len(SPEED_VALUES), figsize=(4.2 * len(SPEED_VALUES), 3.6), sharey=True
    )
    header = "| μ | " + " | ".join(
        f"predator {s} m/s (v* = {v_star(s, speeds):.2f})" for s in SPEED_VALUES
    )
    lines = [header + " |", "|---" * (len(SPEED_VALUES) + 1) + "|"]
    cells: dict[tuple[float, float], str] = {}
    mus = np.linspace(min(MU_VALUES) * 0.9, 1.05, 200)
    for axis, speed in zip(axes, SPEED_VALUES):
        _mu_speed_panel(axis, speed, speeds, rows, mus, cells)
    axes[0].set_ylabel("attacks to learn (20 seeds)")
    axes[0].legend(fontsize=7, loc="upper right")
    _save(figure, ctx.figures / "mu_speed.png")
    for mu in MU_VALUES:
        lines.append(f"| {mu} | " + " | ".join(cells[(mu, s)] for s in SPEED_VALUES) + " |")
    speed_text = ", ".join(f"v = {v:.1f}: {s:.3f}" for v, s in speeds)
    return {
        "mu_speed": "\n".join(lines) + "\n\n" + f"Gait speeds (m/s) measured for the prediction: "
        f"{speed_text}." + _failures(rows),
        "key_1": f"| attacks to learn, μ 0.35, predator 0.14 m/s | {cells[(0.35, 0.14)]} "
        f"| {DESIGN_SET} |",
        "key_2": f"| attacks to learn, μ 1, predator 0.14 m/s | {cells[(1.0, 0.14)]} "
        f"| {DESIGN_SET} |",
        "key_3": f"| attacks to learn, μ 0.35, predator 0.16 m/s | {cells[(0.35, 0.16)]} "
        f"| {DESIGN_SET} |",
    }


# --- the learning trap --------------------------------------------------------------------


def _trap_point(
    axis: Any, k: int, rule: str, rows: list[dict[str, Any]], limit: int, mu: float
) -> str:
    """One μ of one attack-end rule: its final ρ1s drawn, its row of the table returned."""
    members = [
        r
        for r in rows
        if float(r["mu"]) == mu and (rule == "give_up" or float(r["approach_speed"]) == 0.14)
    ]
    values = [_attacks_to_learn(r) for r in members]
    rho1 = spread(float(r["rho1_final"]) for r in members)
    stalled = 0
    for r in members:
        onsets = _floats(r["per_attack.us_onsets"])
        escapes = str(r["per_attack.cs_escape"]).split(";")
        stalled += sum(1 for o, e in zip(onsets, escapes) if o == 0 and e != "True")
    never = sum(1 for v in values if not math.isfinite(v))
    line = (
        f"| {mu} | {rule}{' (old)' if rule == 'give_up' else ''} | "
        f"{_fmt(spread(values), limit=limit)} | {never} | {_fmt(rho1, 2)} | {stalled} |"
    )
    finite = [float(r["rho1_final"]) for r in members]
    axis.scatter(
        np.full(len(finite), mu) + (k - 0.5) * 0.02 + np.linspace(-0.006, 0.006, len(finite)),
        finite,
        s=8,
        color=("tab:orange", "tab:blue")[k],
        alpha=0.6,
        label=f"{rule}" if mu == TRAP_MU[0] else None,
    )
    return line


def _mark_escape_threshold(ctx: Context, axis: Any) -> None:
    """v* at 0.14 m/s as a line, once the gait speeds are measured (by study_mu_speed)."""
    cache = ctx.out / "mu_speed" / "gait_speeds.json"
    if cache.exists():
        threshold = v_star(0.14, [tuple(p) for p in json.loads(cache.read_text())])
        axis.axhline(threshold, color="grey", linestyle=":", linewidth=1)
        axis.annotate(
            f"v* = {threshold:.2f} (escape threshold at 0.14 m/s)",
            (TRAP_MU[0], threshold),
            fontsize=7,
            va="bottom",
        )


def study_trap(ctx: Context) -> dict[str, str]:
    grid = Grid(
        dimensions={"mu": TRAP_MU, "attack_end": ["give_up"]},
        seeds=SEEDS,
        attacks=4,
        fixed=HAND_JITTER,
        stop_when_learned=True,
    )
    old = ctx.sweep("trap", grid)
    # The pursuit rule's runs are those of mu_speed (done already when the studies run in order).
    new = _ok(ctx.sweep("mu_speed", _mu_speed_grid()))
    lines = [
        "| μ | attack end | attacks to learn | never learned (of 20) | final ρ1 "
        "| attacks ended with no US and no escape |",
        "|---|---|---|---|---|---|",
    ]
    figure, axis = plt.subplots(figsize=(6, 3.6))
    for k, (rule, rows, limit) in enumerate((("give_up", _ok(old), 4), ("pursuit", new, 8))):
        for mu in TRAP_MU:
            lines.append(_trap_point(axis, k, rule, rows, limit, mu))
    _mark_escape_threshold(ctx, axis)
    axis.set_xlabel("μ")
    axis.set_ylabel("ρ1 at the end of the run")
    axis.set_title(
        "give_up (at most 4 attacks) stalls below the escape threshold; pursuit does not",
        fontsize=8,
    )
    axis.legend(fontsize=8)
    axis.grid(alpha=0.3)
    _save(figure, ctx.figures / "trap.png")
    trapped = [r for r in _ok(old) if float(r["mu"]) == 0.45]
    pursued = [r for r in new if float(r["mu"]) == 0.45 and float(r["approach_speed"]) == 0.14]
    late = sum(1 for r in trapped if _attacks_to_learn(r) > 4)
    late_pursued = sum(1 for r in pursued if _attacks_to_learn(r) > 4)
    return {
        "trap": "\n".join(lines) + "\n\n" + _failures(old).strip(),
        "key_4": "| not learned in 4 attacks, μ 0.45 (the trap) | "
        f"give_up {late} of {len(trapped)}; pursuit {late_pursued} of {len(pursued)} "
        "| give_up: an outcome (the old rule's trap); pursuit: by construction (the US comes "
        "in every attack the robot cannot escape) |",
    }


# --- controls -----------------------------------------------------------------------------


def _control_grids() -> list[Grid]:
    fixed = (*HAND_JITTER, ("sim_bridge_node", "scenario.trace_gap_s", CONTROL_TRACE_GAP_S))
    return [
        Grid(
            dimensions={"protocol": CONTROL_PROTOCOLS, "input_filter": ["none"]},
            seeds=SEEDS,
            attacks=2,
            fixed=fixed,
        ),
        Grid(
            dimensions={"protocol": TIMED_PROTOCOLS, "input_filter": ["resonator"]},
            seeds=SEEDS,
            attacks=2,
            fixed=fixed,
        ),
    ]


def study_controls(ctx: Context) -> dict[str, str]:
    rows = []
    for k, grid in enumerate(_control_grids()):
        rows += ctx.sweep(f"controls/{FILTERS[k]}", grid)
    lines = [
        "| protocol | input_filter | ρ1 after 2 attacks | US onsets with the CS on "
        "| T = US − CS onset in attack 1 (s) | US − end of the sound in attack 1 (s) "
        "| what sets ρ1 |",
        "|---|---|---|---|---|---|---|",
    ]
    figure, axis = plt.subplots(figsize=(8, 3.6))
    key_rho1 = []
    for k, kind in enumerate(FILTERS):
        for i, protocol in enumerate(CONTROL_PROTOCOLS):
            members = _select(rows, protocol=protocol, input_filter=kind)
            if not members:
                continue
            rho1 = spread(float(r["rho1_final"]) for r in members)
            if kind == "none":
                key_rho1.append(f"{rho1['median']:.2f}")
            paired = spread(float(r["paired_us_onsets_total"]) for r in members)
            intervals = [_floats(r["per_attack.cs_onset_to_us_s"])[0] for r in members]
            known = [t for t in intervals if t is not None]
            interval = _fmt(spread(known), 1) if known else "— (no CS before the US)"
            gaps = [_floats(r["per_attack.sound_offset_to_us_s"])[0] for r in members]
            gap = [g for g in gaps if g is not None]
            silent = _fmt(spread(gap), 2) if gap else "—"
            what = CONTROL_KINDS.get((protocol, kind), FILTERED_KIND)
            cells = (protocol, kind, _fmt(rho1, 2), _fmt(paired), interval, silent, what)
            lines.append("| " + " | ".join(cells) + " |")
            spread_bars(
                axis,
                [i + (k - 0.5) * 0.25],
                [rho1],
                marker="os"[k],
                color=("tab:blue", "tab:orange")[k],
                label=kind if i == 0 else None,
            )
    axis.set_xticks(range(len(CONTROL_PROTOCOLS)), CONTROL_PROTOCOLS)
    axis.set_ylabel("ρ1 after 2 attacks (μ = 0.35)")
    axis.set_title("controls: median and central 95 % of 20 seeds", fontsize=9)
    axis.legend(title="input_filter", fontsize=8)
    axis.grid(alpha=0.3)
    _save(figure, ctx.figures / "controls.png")
    return {
        "controls": "\n".join(lines) + "\n\n" + _failures(rows).strip(),
        "key_5": "| ρ1 after 2 attacks: "
        + ", ".join(CONTROL_PROTOCOLS)
        + " | "
        + ", ".join(key_rho1)
        + " | checks of the pipeline: 2μ where both attacks are paired, 0 by construction where "
        "there is no US, no CS or the CS is off at the US onset |",
    }


# --- sound duration -----------------------------------------------------------------------


def study_duration(ctx: Context) -> dict[str, str]:
    grid = Grid(
        dimensions={"sound_duration": DURATIONS_S, "input_filter": FILTERS},
        seeds=SEEDS,
        attacks=1,
        fixed=HAND_JITTER,
    )
    rows = ctx.sweep("duration", grid)
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    lines = [
        "| sound (s) | input_filter | Δρ1 of the first pairing | seeds that learned "
        "| US onset after the sound ended (s) |",
        "|---|---|---|---|---|",
    ]
    for k, kind in enumerate(FILTERS):
        xs, ys = [], []
        stats = []
        for duration in DURATIONS_S:
            members = _select(rows, sound_duration=duration, input_filter=kind)
            delta = [float(_floats(r["per_attack.delta_rho1"])[0] or 0.0) for r in members]
            after = [
                (_floats(r["per_attack.cs_onset_to_us_s"])[0] or math.nan) - duration
                for r in members
            ]
            xs += after
            ys += delta
            s = spread(delta)
            stats.append(s)
            learned = sum(1 for d in delta if d > 0.01)
            lines.append(
                f"| {duration:g} | {kind} | {_fmt(s, 3)} | {learned} of {len(delta)} | "
                f"{_fmt(spread(a for a in after if math.isfinite(a)), 1)} |"
            )
        color = ("tab:blue", "tab:orange")[k]
        axes[0].scatter(xs, ys, s=10, alpha=0.6, color=color, label=kind)
        spread_bars(axes[1], DURATIONS_S, stats, marker="os"[k], color=color, label=kind)
    axes[0].axvline(0, color="grey", linewidth=0.6)
    axes[0].set_xlabel("US onset − end of the sound (s; < 0: the sound still on)")
    axes[0].set_ylabel("Δρ1 in the attack (μ = 0.35)")
    axes[0].set_title("each run (20 seeds per duration)", fontsize=9)
    axes[1].set_xlabel("sound duration (s), from the start of the approach")
    axes[1].set_title("median and central 95 %", fontsize=9)
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(title="input_filter", fontsize=8)
    _save(figure, ctx.figures / "duration.png")
    return {"duration": "\n".join(lines) + "\n\n" + _failures(rows).strip()}


# --- extinction ---------------------------------------------------------------------------


def study_extinction(ctx: Context) -> dict[str, str]:
    grid = Grid(
        dimensions={"protocol": ["cs_only"], "rho1_initial": [EXTINCTION_RHO1]},
        seeds=SEEDS,
        attacks=6,
        fixed=HAND_JITTER,
    )
    rows = _ok(ctx.sweep("extinction", grid))
    lines = ["| CS-alone attack | ρ1 after it | seeds escaping on the sound |", "|---|---|---|"]
    for k in range(6):
        rho1 = spread(_floats(r["per_attack.rho1_after"])[k] or math.nan for r in rows)
        escapes = sum(1 for r in rows if str(r["per_attack.cs_escape"]).split(";")[k] == "True")
        lines.append(f"| {k + 1} | {_fmt(rho1, 2)} | {escapes} of {len(rows)} |")
    last = spread(_floats(r["per_attack.rho1_after"])[-1] or math.nan for r in rows)
    return {
        "extinction": "\n".join(lines),
        "key_6": f"| extinction: ρ1 after 6 sound-alone attacks from {EXTINCTION_RHO1} | "
        f"{_fmt(last, 2)} | by construction: the rule has no extinction (no US, no change) |",
    }


# --- speed-up -----------------------------------------------------------------------------


def _span_s(rows: Sequence[dict[str, Any]]) -> float:
    """Wall time from the first start to the last finish of ``rows``' runs."""
    return max(float(r["finished_at"]) for r in rows) - min(float(r["started_at"]) for r in rows)


def study_speedup(ctx: Context) -> dict[str, str]:
    grid = Grid(dimensions={"mu": [1.0]}, seeds=list(range(200, 208)), attacks=1)
    spans = {}
    for jobs in (1, 2):
        spans[jobs] = _span_s(
            run_sweep(grid, ctx.out / f"speedup/jobs{jobs}", jobs=jobs, out=ctx.say)
        )
    one, two = spans[1], spans[2]
    return {
        "speedup": f"8 runs (μ = 1, one attack each, nodes in the run's process): {one:.0f} s "
        f"with `--jobs 1`, {two:.0f} s with `--jobs 2`: a speed-up of {one / two:.2f} on this "
        "machine's 2 cores (shared with other work)."
    }


STUDIES: dict[str, Callable[[Context], dict[str, str]]] = {
    "window": study_window,
    "seeds": study_seeds,
    "mu_speed": study_mu_speed,
    "trap": study_trap,
    "controls": study_controls,
    "duration": study_duration,
    "extinction": study_extinction,
    "speedup": study_speedup,
}


# --- the documents ------------------------------------------------------------------------


def replace_blocks(text: str, blocks: dict[str, str]) -> tuple[str, list[str]]:
    """``text`` with each ``<!-- science:NAME -->…<!-- /science:NAME -->`` block's body
    replaced by ``blocks[NAME]``; returns the new text and the names it had no marker for."""
    missing = []
    for name, body in blocks.items():
        start, end = f"<!-- science:{name} -->", f"<!-- /science:{name} -->"
        if start not in text or end not in text:
            missing.append(name)
            continue
        head, rest = text.split(start, 1)
        _, tail = rest.split(end, 1)
        text = f"{head}{start}\n{body.strip()}\n{end}{tail}"
    return text, missing


def provenance(out: Path, command: str) -> str:
    """Which commit the runs of the studies in ``out`` ran on, how long each study's runs took
    (from the first start to the last finish in its rows), and the command that regenerates
    them."""
    from amos_studies.sweep import read_csv

    by_commit: dict[str, list[str]] = {}
    spans = []
    for table in sorted(out.rglob("sweep.csv")):
        study = str(table.parent.relative_to(out))
        rows = read_csv(table)
        for commit in sorted({row.get("commit") or "unknown" for row in rows}):
            by_commit.setdefault(commit, []).append(study)
        starts = [float(r["started_at"]) for r in rows if r.get("started_at")]
        ends = [float(r["finished_at"]) for r in rows if r.get("finished_at")]
        if starts and ends:
            spans.append((study, len(rows), max(ends) - min(starts)))
    times = ", ".join(
        f"{name} {n} runs in " + (f"{t / 60:.0f} min" if t >= 120 else f"{t:.0f} s")
        for name, n, t in spans
    )
    total = sum(seconds for _, _, seconds in spans)
    return (
        "The runs were computed on commit "
        + "; ".join(f"`{c}` ({', '.join(studies)})" for c, studies in sorted(by_commit.items()))
        + f"; figures and tables drawn {time.strftime('%Y-%m-%d')}. Regenerate everything from a "
        f"clean checkout with `{command}` (it resumes: runs already in the output folder are not "
        f"repeated). Wall time of the runs, two at once: {times}; {total / 60:.0f} min in all."
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="sweep.sh --science", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="output folder (resumable)")
    parser.add_argument("--docs", type=Path, help="docs folder to update (science.md, science/)")
    parser.add_argument("--readme", type=Path, help="README to update (default DOCS/../README.md)")
    parser.add_argument("--only", help=f"comma-separated studies of: {', '.join(STUDIES)}")
    parser.add_argument(
        "--seeds", type=int, default=len(SEEDS), help="seeds per grid point (20; fewer to try out)"
    )
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--scheduler")
    options = parser.parse_args(argv)
    if options.seeds < 1:
        parser.error("--seeds must be at least 1")
    SEEDS[:] = (
        SEEDS[: options.seeds]
        if options.seeds <= len(SEEDS)
        else list(range(SEEDS[0], SEEDS[0] + options.seeds))
    )
    names = options.only.split(",") if options.only else list(STUDIES)
    unknown = [n for n in names if n not in STUDIES]
    if unknown:
        parser.error(f"unknown studies {unknown}; known: {', '.join(STUDIES)}")
    figures = (options.docs / "science") if options.docs else options.out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    options.out.mkdir(parents=True, exist_ok=True)
    ctx = Context(options.out, options.jobs, options.scheduler, figures)
    blocks: dict[str, str] = {}
    for name in names:
        print(f"science: study {name}", flush=True)
        blocks.update(STUDIES[name](ctx))
    keys = sorted(name for name in blocks if name.startswith("key_"))
    if keys:
        rows = [blocks.pop(name) for name in keys]
        blocks["key"] = (
            "| 20 seeds: median [central 95 %]; pred. = ceil(v*/μ) + 1 | result | what it is |\n"
            "|---|---|---|\n" + "\n".join(rows)
        )
    command = "nice -n 15 ./scripts/sweep.sh --science --out results/science --docs docs"
    blocks["provenance"] = provenance(options.out, command)
    (options.out / "tables.md").write_text(
        "\n\n".join(f"## {name}\n\n{body}" for name, body in blocks.items()) + "\n"
    )
    if options.docs:
        targets = [options.docs / "science.md", options.readme or options.docs.parent / "README.md"]
        for target in targets:
            text, _ = replace_blocks(target.read_text(), blocks)
            target.write_text(text)
        print(f"science: updated {', '.join(str(t) for t in targets)} and {figures}")
    print(f"science: tables in {options.out / 'tables.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
