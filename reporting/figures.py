"""Report figures: deterministic matplotlib PNGs embedded as data URIs.

Each function takes tables (pandas / xarray) and returns a Figure; the report
embeds it with :func:`png_data_uri`. PNG metadata is fixed and no timestamp
is written, so the same data give the same bytes.
"""

from __future__ import annotations

import base64
import functools
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

#: the report's figure style. It is applied around each figure's making and its saving
#: (:func:`styled`, ``plt.rc_context``), never to matplotlib's global settings: in Snakemake's
#: process the kit's own figures (``pipeline.derive.figures``) are drawn too, and their bytes must not
#: depend on whether a report was drawn in that process before them
STYLE = {"figure.dpi": 100, "savefig.dpi": 100, "font.size": 9, "axes.grid": True,
         "grid.alpha": 0.3, "svg.hashsalt": "teardown", "path.simplify": True}


def styled(fn):
    """Run ``fn`` under :data:`STYLE`: a figure function, or the saving of one (``savefig.dpi``
    and ``path.simplify`` are read when the figure is drawn)."""

    @functools.wraps(fn)
    def with_style(*args, **kwargs):
        with plt.rc_context(STYLE):
            return fn(*args, **kwargs)

    return with_style

BAND_PCT = 3.0


@styled
def png_data_uri(fig, *, tight: bool = True) -> str:
    """Encode a figure as a ``data:image/png;base64,...`` URI and close it.

    ``tight``: crop to what is drawn (matplotlib's ``bbox_inches="tight"``, which draws
    the figure once more to measure it); a figure that sets its own margins
    (:func:`_margins_in`) passes ``False``.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, bbox_inches="tight" if tight else None)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _margins_in(fig, *, left: float, right: float, top: float, bottom: float) -> None:
    """Fix a figure's margins in inches [in], whatever its size.

    The runs' figures (two per run, most of the report's drawing) set their
    margins so, instead of being measured and cropped on saving (a second draw
    of each figure).
    """
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, top=1.0 - top / h, bottom=bottom / h)


def file_data_uri(path) -> str:
    """Embed an existing PNG file."""
    with open(path, "rb") as f:
        return "data:image/png;base64," + base64.b64encode(f.read()).decode("ascii")


@styled
def error_chart(rows: pd.DataFrame, band_pct: float = BAND_PCT):
    """Model error against measured mpg per phase, with the ±band; calibration targets apart.

    Parameters
    ----------
    rows : DataFrame
        ``label``, ``error_pct`` and optionally ``measured_lo_pct``/``measured_hi_pct``
        (the measured min and max relative to the measured average) [%], ``role``
        (``calibration`` or ``validation``: drawn as filled circles and open diamonds,
        calibration rows first, a line between) and ``ref:<model>`` columns (another
        model's error [%], drawn as grey crosses).
    """
    n = len(rows)
    fig, ax = plt.subplots(figsize=(8.5, 0.35 * n + 1.2))
    y = np.arange(n)[::-1]
    ax.axvspan(-band_pct, band_pct, color="tab:green", alpha=0.12, label=f"±{band_pct:g} %")
    if "measured_lo_pct" in rows:
        ax.hlines(y, rows["measured_lo_pct"], rows["measured_hi_pct"], color="0.4", lw=3, alpha=0.5,
                  label="measured min–max")
    err = rows["error_pct"].to_numpy(dtype=float)
    role = rows["role"].to_numpy() if "role" in rows else np.full(n, "validation")
    colors = np.where(np.abs(err) <= band_pct, "tab:blue", "tab:red")
    cal = role == "calibration"
    if cal.any():
        ax.scatter(err[cal], y[cal], c=colors[cal], marker="o", zorder=3, label="model, calibration target (fitted)")
    if (~cal).any():
        ax.scatter(err[~cal], y[~cal], facecolors="none", edgecolors=colors[~cal], marker="D", lw=1.5, zorder=3,
                   label="model, validation (never fitted)")
    if cal.any() and (~cal).any():
        ax.axhline(y[cal].min() - 0.5, color="0.3", lw=0.8, ls="--")
    for k, col in enumerate(c for c in rows.columns if str(c).startswith("ref:")):
        ax.scatter(rows[col].to_numpy(float), y, marker="x", color=("0.35", "tab:purple", "tab:brown")[k % 3],
                   zorder=4, label=f"{str(col).removeprefix('ref:')} (reference model)")
    if "model_lo_pct" in rows and np.isfinite(rows["model_lo_pct"].to_numpy(float)).any():
        lo, hi = rows["model_lo_pct"].to_numpy(float), rows["model_hi_pct"].to_numpy(float)
        ok = np.isfinite(lo) & np.isfinite(hi)
        ax.errorbar(err[ok], y[ok] - 0.18, xerr=np.vstack([err[ok] - lo[ok], hi[ok] - err[ok]]), fmt="none",
                    ecolor="tab:orange", elinewidth=1.6, capsize=3, zorder=2,
                    label="model 95 % interval (raw-data scatter)")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(y, rows["label"])
    reach = np.abs(err)
    if "model_lo_pct" in rows:
        reach = np.fmax(reach, np.fmax(np.abs(rows["model_lo_pct"].to_numpy(float)),
                                       np.abs(rows["model_hi_pct"].to_numpy(float))))
    lim = max(band_pct * 2, np.nanmax(reach) * 1.15 if n else 1)
    ax.set_xlim(-lim, lim)
    ax.set_xlabel("error in mpg against the measured average [%]")
    ax.set_ylim(-0.7, n - 0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


MPS_TO_MPH = 3600.0 / 1609.344


@styled
def sensitivity_chart(labels, shares: pd.DataFrame,
                      xlabel: str = "share of the variance of phase mpg [%] (one input resampled at a time)"):
    """Each phase's mpg variance split by input: one stacked bar per phase (shares sum to 1).

    Parameters
    ----------
    labels : sequence of str
        One label per phase (bar).
    shares : DataFrame
        One column per input (or part of an uncertainty budget), one row per phase: its share of the
        variance [-] (``reports/<v>/uncertainty.csv``, ``share_*`` or ``u2_share_*``;
        ``reports/<v>/validation.csv``, ``share_*``).
    xlabel : str
        What the shares are of.
    """
    n = len(labels)
    fig, ax = plt.subplots(figsize=(8.5, 0.35 * n + 1.4))
    y = np.arange(n)[::-1]
    left = np.zeros(n)
    # more parts than ten (an uncertainty budget: step, each input, each derivation) need twenty colours
    n_colours = 10 if shares.shape[1] <= 10 else 20
    cmap = plt.get_cmap(f"tab{n_colours}")
    for k, col in enumerate(shares.columns):
        w = np.nan_to_num(shares[col].to_numpy(float))
        ax.barh(y, 100 * w, left=100 * left, color=cmap(k % n_colours), label=str(col), height=0.7)
        left += w
    ax.set_yticks(y, labels)
    ax.set_xlim(0, 100)
    ax.set_xlabel(xlabel)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


def _series(ds, name):
    """A trace variable in report units (speeds in mph), or None if absent."""
    if name == "target_speed_mph" and "target_speed_mps" in ds:
        return ds["target_speed_mps"].values.astype(float) * MPS_TO_MPH
    if name == "vehicle_speed_mph" and "speed_mps" in ds:
        return ds["speed_mps"].values.astype(float) * MPS_TO_MPH
    if name in ds:
        return ds[name].values.astype(float)
    return None


@styled
def trace_panel(ds, title: str, measured: pd.DataFrame | None = None):
    """Speed, engine speed, gear, converter slip, torque, fuel rate and cumulative fuel over time.

    ``ds`` is a simulator trace (``simulate.results.trace_dataset``); ``measured``
    an optional measured run of the kit (``traces/<test_id>.csv``), drawn in red.
    """
    t = ds["time_s"].values
    panels = [
        ("vehicle speed [mph]", [("target_speed_mph", "target"), ("vehicle_speed_mph", "model")],
         [("vehicle_speed_mph", "test")]),
        ("engine speed [rpm]", [("engine_speed_rpm", "model")], [("engine_speed_rpm", "test")]),
        ("gear", [("gear", "model")], [("gear", "test")]),
        ("converter slip [rpm]", [("converter_slip_rpm", "model")], [("tc_slip_rpm", "test")]),
        ("torque [Nm]", [("engine_torque_Nm", "engine"), ("trans_output_torque_Nm", "trans. output / 10")],
         [("trans_output_torque_Nm", "test output / 10")]),
        ("fuel rate [g/s]", [("fuel_map_g_per_s", "map only"), ("fuel_g_per_s", "with transient terms")],
         [("fuel_g_per_s", "test")]),
        ("cumulative fuel [g]", [("cumulative_fuel_g", "model")], []),
    ]
    panels = [p for p in panels if any(_series(ds, v) is not None for v, _ in p[1])]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9.5, 1.45 * len(panels) + 0.6), sharex=True)
    _margins_in(fig, left=0.85, right=0.15, top=0.3, bottom=0.45)
    axes = np.atleast_1d(axes)
    for ax, (label, series, tests) in zip(axes, panels):
        for var, name in series:
            y = _series(ds, var)
            if y is None:
                continue
            if var == "trans_output_torque_Nm":
                y = y / 10.0
            style = dict(lw=0.8)
            if name == "target":
                style = dict(lw=1.6, color="0.6")
            ax.plot(t, y, label=name, drawstyle="steps-post" if var == "gear" else "default", **style)
        if measured is not None:
            for var, name in tests:
                if var in measured:
                    y = measured[var].to_numpy(float)
                    if var == "trans_output_torque_Nm":
                        y = y / 10.0
                    ax.plot(measured["time_s"], y, lw=0.8, color="tab:red", alpha=0.8, label=name)
        ax.set_ylabel(label, fontsize=8)
        if len(ax.get_lines()) > 1:
            ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    # the y labels in one column, a fixed distance left of the axes [in]: matplotlib's
    # align_ylabels measures every tick label of every panel at each draw
    label_x = -0.62 / (axes[0].get_position().width * fig.get_size_inches()[0])
    for ax in axes:
        ax.yaxis.set_label_coords(label_x, 0.5)
    return fig


@styled
def fuel_histograms(ds, title: str):
    """Where the fuel goes: by vehicle speed bin and by cycle-time bin [g]."""
    t = ds["time_s"].values
    dt = np.gradient(t)
    fuel_g = _series(ds, "fuel_g_per_s") * dt
    v = _series(ds, "vehicle_speed_mph")
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.5, 2.6))
    _margins_in(fig, left=0.7, right=0.15, top=0.55, bottom=0.5)
    vb = np.arange(0, max(10.0, np.nanmax(v)) + 5, 5)
    a.hist(v, bins=vb, weights=fuel_g, color="tab:blue")
    a.set_xlabel("vehicle speed [mph]")
    a.set_ylabel("fuel [g]")
    a.set_title("fuel by vehicle speed", fontsize=9)
    tb = np.linspace(t[0], t[-1], 31)
    b.hist(t, bins=tb, weights=fuel_g, color="tab:orange")
    b.set_xlabel("cycle time [s]")
    b.set_title("fuel by cycle time", fontsize=9)
    fig.suptitle(title, fontsize=9)
    return fig


@styled
def energy_bar(table: pd.DataFrame, sinks: list[str], source: str | None = None,
               title: str = "Where the engine's brake work goes, per run"):
    """Stacked bar of the energy sinks per run [MJ], with the source marked.

    Parameters
    ----------
    table : DataFrame
        One row per run: ``label``, the sink columns [J] and optionally ``source`` [J].
    sinks : list of str
        Sink columns, stacked in this order.
    source : str, optional
        Column of the source the sinks must add up to (drawn as a black tick).
    """
    fig, ax = plt.subplots(figsize=(9.5, 0.42 * len(table) + 1.8))
    y = np.arange(len(table))[::-1]
    cmap = plt.get_cmap("tab20")
    pos_left = np.zeros(len(table))
    neg_left = np.zeros(len(table))
    for i, s in enumerate(sinks):
        vals = np.nan_to_num(table[s].to_numpy(dtype=float) / 1e6)
        left = np.where(vals >= 0, pos_left, neg_left)
        ax.barh(y, vals, left=left, color=cmap(i % 20), label=s.removesuffix("_J").replace("_", " "))
        pos_left = pos_left + np.where(vals >= 0, vals, 0.0)
        neg_left = neg_left + np.where(vals < 0, vals, 0.0)
    if source is not None and source in table:
        ax.scatter(table[source].to_numpy(float) / 1e6, y, marker="|", s=400, color="k", zorder=4,
                   label=source.removesuffix("_J").replace("_", " ") + " (source)")
    ax.axvline(0, color="k", lw=0.6)
    ax.set_yticks(y, table["label"])
    ax.set_xlabel("energy [MJ]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    return fig
