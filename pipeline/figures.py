"""Shared layout of the pipeline's per-gear figures (one panel per gear, any gear count)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def gear_grid(n_gears: int, *, max_columns: int = 3):
    """A figure with one panel per gear, ``max_columns`` wide; returns ``(fig, axes)`` (2-D)."""
    ncol = min(max_columns, n_gears)
    nrow = math.ceil(n_gears / ncol)
    return plt.subplots(nrow, ncol, figsize=(4 * ncol, 3.2 * nrow), sharex=True, sharey=True, squeeze=False)


def finish_gear_grid(fig, axes, n_gears: int, *, xlabel: str, ylabel: str, title: str) -> None:
    """Hide the panels past the last gear, label the outer axes, add the title."""
    for ax in axes.flat[n_gears:]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)
    fig.suptitle(title)
    fig.tight_layout()
