"""Plots of the experiments (matplotlib, Agg backend, nothing shown on screen)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from hmlv._io import atomic_output

__all__ = ["new_figure", "line_plot", "bar_plot", "save_figure"]


def new_figure(n_panels: int = 1, width: float = 5.0, height: float = 3.6):
    """A figure with ``n_panels`` axes side by side (Agg backend)."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width * n_panels, height), dpi=100, layout="constrained")
    axes = [figure.add_subplot(1, n_panels, k + 1) for k in range(n_panels)]
    return figure, axes


def line_plot(ax, x: Sequence[float], series: Mapping[str, Sequence[float]], xlabel: str,
              ylabel: str, title: str, ylim=(0.0, 1.05)) -> None:
    """One line per series (NaN points are gaps), with markers and a legend."""
    styles = ["o-", "s--", "^-", "v--", "D-", "x--", "*-", "+--"]
    for k, (label, ys) in enumerate(series.items()):
        ax.plot(list(x), [float("nan") if v is None else v for v in ys],
                styles[k % len(styles)], label=label, markersize=4)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)


def bar_plot(ax, groups: Sequence[str], series: Mapping[str, Sequence[float]], ylabel: str,
             title: str, ylim=(0.0, 1.05)) -> None:
    """Grouped bars: one group per entry of ``groups``, one bar per series."""
    n = max(1, len(series))
    width = 0.8 / n
    for k, (label, ys) in enumerate(series.items()):
        xs = [i + (k - (n - 1) / 2) * width for i in range(len(groups))]
        ax.bar(xs, [0.0 if v is None or v != v else v for v in ys], width, label=label)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups, fontsize=7, rotation=20)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7)


def save_figure(figure, path: str | os.PathLike) -> Path:
    """Save ``figure`` as PNG through a temporary file, then rename."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(target, "wb", what="figure") as handle:
        figure.savefig(handle, format="png")
    return target
