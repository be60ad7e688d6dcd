"""The paper's Fig. 2 redrawn from a run: panels M, rho1, v, US, CS (and the predator) over time."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

PANELS = (
    ("m_tc", "M (TR1, rad)"),
    ("rho1", "ρ1"),
    ("v", "v"),
    ("us", "US"),
    ("cs", "CS"),
    ("predator_distance", "predator (m)"),
)


def _draw_run(axes: Sequence[Any], columns: Mapping[str, Sequence[float]], metrics: dict) -> None:
    t = np.asarray(columns["t"])
    for axis, (name, label) in zip(axes, PANELS):
        values = np.asarray(columns[name], dtype=float)
        if name == "predator_distance":
            values = np.where(np.isfinite(values), values, np.nan)
        drawstyle = "steps-post" if name in ("us", "cs") else "default"
        axis.plot(t, values, linewidth=0.8 if name == "m_tc" else 1.2, drawstyle=drawstyle)
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
        for attack in metrics["attacks"]:
            axis.axvspan(attack["start_s"], attack["end_s"], color="tab:red", alpha=0.08)
    for attack in metrics["attacks"]:
        mark = "CS escape" if attack["cs_escape"] else f"{attack['us_onsets']} US"
        axes[0].annotate(
            f"attack {attack['index']}\n{mark}",
            xy=(attack["start_s"], 1.0),
            xycoords=("data", "axes fraction"),
            va="bottom",
            fontsize=7,
        )
    axes[-1].set_xlabel("time (s)")
    title = f"profile {metrics['profile']}, μ = {metrics['mu']}"
    learn = metrics["attacks_to_learn"]
    title += f": escapes on the sound alone from attack {learn}" if learn else ": no CS escape"
    axes[0].set_title(title, fontsize=9, pad=22)


def draw(
    runs: Sequence[tuple[Mapping[str, Sequence[float]], dict]],
    path: Path,
) -> None:
    """One column of panels per run (two runs side by side for a profile comparison)."""
    figure, axes = plt.subplots(
        len(PANELS),
        len(runs),
        sharex="col",
        figsize=(7.5 * len(runs), 9),
        squeeze=False,
    )
    for column, (columns, metrics) in enumerate(runs):
        _draw_run(axes[:, column], columns, metrics)
    figure.suptitle(
        "AMOS learns that the 300 Hz sound predicts the predator (cf. the paper's Fig. 2)"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
