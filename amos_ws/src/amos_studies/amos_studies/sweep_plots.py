"""The summary plot of a sweep: per grid point, the median and the central 95 % interval over the
seeds of attacks-to-learn and of the final rho1 (from summary.csv's rows)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

PANELS = (("attacks_to_learn", "attacks to learn"), ("rho1_final", "final ρ1"))


def _distinct(rows: Sequence[dict[str, Any]], name: str) -> list[Any]:
    seen: list[Any] = []
    for row in rows:
        if row[name] not in seen:
            seen.append(row[name])
    return seen


def _as_float(value: Any) -> float | None:
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def summary_plot(summary: Sequence[dict[str, Any]], dimensions: Sequence[str], path: Path) -> None:
    """x = the first dimension with several values (categories if not numeric); one line per
    combination of the other varied dimensions. Runs that never learned are drawn at the top
    of the attacks panel (open markers, 'never')."""
    if not summary:
        return
    varied = [d for d in dimensions if len(_distinct(summary, d)) > 1]
    x_name = varied[0] if varied else None
    series_names = varied[1:]
    figure, axes = plt.subplots(1, len(PANELS), figsize=(5.2 * len(PANELS), 3.8))
    x_values = _distinct(summary, x_name) if x_name else ["all"]
    numeric = x_name is not None and all(_as_float(v) is not None for v in x_values)
    positions = {v: (_as_float(v) if numeric else i) for i, v in enumerate(x_values)}
    series: dict[tuple, list[dict[str, Any]]] = {}
    for row in summary:
        series.setdefault(tuple(row[n] for n in series_names), []).append(row)
    # Where "never" and unbounded intervals are drawn: above every finite value of the panel.
    finite_top = max(
        [
            float(r[f"attacks_to_learn.{stat}"])
            for r in summary
            for stat in ("median", "low", "high")
            if math.isfinite(float(r[f"attacks_to_learn.{stat}"]))
        ]
        or [1.0]
    )
    for axis, (name, label) in zip(axes, PANELS):
        for key, rows in series.items():
            xs, mid, low, high, never = [], [], [], [], []
            for row in rows:
                x = positions[row[x_name]] if x_name else 0
                m, lo, hi = (float(row[f"{name}.{s}"]) for s in ("median", "low", "high"))
                if not math.isfinite(m):
                    never.append(x)
                    continue
                xs.append(x)
                mid.append(m)
                low.append(m - lo)
                high.append((hi if math.isfinite(hi) else finite_top + 1) - m)
            text = ", ".join(f"{n} {v}" for n, v in zip(series_names, key)) or None
            line = axis.errorbar(xs, mid, yerr=[low, high], marker="o", capsize=3, label=text)
            if never:
                axis.plot(
                    never,
                    [finite_top + 1] * len(never),
                    linestyle="none",
                    marker="o",
                    markerfacecolor="none",
                    color=line[0].get_color(),
                )
        axis.set_ylabel(label)
        axis.set_xlabel(x_name or "")
        if not numeric:
            axis.set_xticks(list(positions.values()), [str(v) for v in x_values])
        axis.grid(alpha=0.3)
    axes[0].set_title("median and central 95 % of seeds (open: never learned)", fontsize=8)
    if len(series) > 1:
        axes[-1].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def spread_bars(
    axis: Any, positions: Sequence[float], stats: Sequence[dict[str, float]], **style
) -> None:
    """Median markers with the central 95 % interval as error bars (for the science figures)."""
    mid = np.array([s["median"] for s in stats], dtype=float)
    low = np.array([s["low"] for s in stats], dtype=float)
    high = np.array([s["high"] for s in stats], dtype=float)
    axis.errorbar(positions, mid, yerr=[mid - low, high - mid], capsize=3, **style)
