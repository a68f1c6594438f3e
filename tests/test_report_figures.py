"""The runs' figures set their own margins (no crop on saving): nothing drawn may fall outside them.

The expected layout is geometric: every text a figure draws lies inside the
canvas, and each panel's y label clears its tick labels. The traces are
synthetic and chosen wide: six-digit engine speeds and negative five-digit
torques give the widest tick labels a kit plausibly produces.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from reporting import figures as F


def _trace(scale: float) -> xr.Dataset:
    """A 600 s trace at 0.1 s whose values reach ``scale`` times a car's usual ones."""
    t = np.arange(0.0, 600.0, 0.1)
    wave = np.sin(t / 37.0)
    data = {
        "target_speed_mps": 20.0 * (1.0 + wave),
        "speed_mps": 20.0 * (1.0 + wave),
        "engine_speed_rpm": scale * 3000.0 * (1.2 + wave),
        "gear": np.floor(4.5 + 4.4 * wave),
        "converter_slip_rpm": scale * 400.0 * wave,
        "engine_torque_Nm": scale * 300.0 * wave,
        "trans_output_torque_Nm": scale * 3000.0 * wave,
        "fuel_map_g_per_s": 2.0 * (1.0 + wave),
        "fuel_g_per_s": 2.1 * (1.0 + wave),
        "cumulative_fuel_g": scale * np.cumsum(2.0 * (1.0 + wave)) * 0.1,
    }
    ds = xr.Dataset({k: ("time", v) for k, v in data.items()}, coords={"time": np.arange(t.size)})
    ds["time_s"] = ("time", t)
    return ds


def _outside(fig) -> list:
    """What ``fig`` draws beyond its canvas: the overhang of its tight box on each side [in]."""
    fig.canvas.draw()
    box = fig.get_tightbbox(fig.canvas.get_renderer())  # what is drawn, in inches
    width, height = fig.get_size_inches()
    sides = {"left": -box.x0, "bottom": -box.y0, "right": box.x1 - width, "top": box.y1 - height}
    return [(side, round(over, 3)) for side, over in sides.items() if over > 0.005]


def _drawn_ytick_boxes(ax, renderer) -> list:
    """The window boxes of the y tick labels ``ax`` draws (ticks inside its limits)."""
    lo, hi = sorted(ax.get_ylim())
    return [tick.label1.get_window_extent(renderer) for tick in ax.yaxis.get_major_ticks()
            if lo <= tick.get_loc() <= hi and tick.label1.get_visible() and tick.label1.get_text()]


@pytest.mark.parametrize("scale", [1.0, 30.0])
def test_trace_panel_draws_inside_its_margins(scale):
    fig = F.trace_panel(_trace(scale), "a long title of a run, at its test weight")
    try:
        assert _outside(fig) == []
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            label = ax.yaxis.label.get_window_extent(renderer)
            ticks = _drawn_ytick_boxes(ax, renderer)
            assert ticks, "a panel without tick labels"
            assert label.x1 <= min(b.x0 for b in ticks), ax.get_ylabel()
        # one column of y labels: their baselines (the right edge of a rotated label) line up
        assert len({round(ax.yaxis.label.get_window_extent(renderer).x1, 3) for ax in fig.axes}) == 1
    finally:
        F.plt.close(fig)


@pytest.mark.parametrize("scale", [1.0, 30.0])
def test_fuel_histograms_draw_inside_their_margins(scale):
    title = "a long title of a run, at its test weight"
    fig = F.fuel_histograms(_trace(scale), title)
    try:
        assert _outside(fig) == []
        renderer = fig.canvas.get_renderer()
        top = next(t for t in fig.texts if t.get_text() == title).get_window_extent(renderer)
        for ax in fig.axes:  # the run's title clears each histogram's own
            assert ax.title.get_window_extent(renderer).y1 <= top.y0, ax.get_title()
    finally:
        F.plt.close(fig)


def test_report_figures_leave_matplotlib_settings_alone():
    """Importing the report's figures and drawing one changes no global matplotlib setting.

    In Snakemake's process the kit's figures (pipeline.derive.figures, matplotlib's defaults) are
    drawn beside the report's; a style set globally would change their bytes after a report
    had run in that process. A new process, so the module is imported for the first time.
    """
    import subprocess
    import sys

    code = (
        "import json, matplotlib\n"
        "matplotlib.use('Agg')\n"
        "before = {k: repr(v) for k, v in matplotlib.rcParams.items()}\n"
        "import numpy as np, xarray as xr\n"
        "from reporting import figures as F\n"
        "t = np.arange(0.0, 60.0, 0.1)\n"
        "ds = xr.Dataset({k: ('time', np.sin(t) + 1) for k in ('speed_mps', 'engine_speed_rpm', 'fuel_g_per_s')})\n"
        "ds['time_s'] = ('time', t)\n"
        "F.png_data_uri(F.trace_panel(ds, 'run'), tight=False)\n"
        "after = {k: repr(v) for k, v in matplotlib.rcParams.items()}\n"
        "print(json.dumps(sorted(k for k in before if before[k] != after[k])))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_report_figures_are_made_and_saved_in_the_report_style():
    """The style (9 pt text, against matplotlib's 10) reaches the figure: its labels, and the tick
    labels it draws on saving (new ticks copy the first tick's, made with the axes)."""
    fig = F.trace_panel(_trace(1.0), "run")
    assert fig.axes[-1].xaxis.label.get_fontsize() == F.STYLE["font.size"]
    F.png_data_uri(fig, tight=False)
    drawn = [t for ax in fig.axes for t in ax.get_yticklabels() if t.get_text()]
    assert drawn and {t.get_fontsize() for t in drawn} == {F.STYLE["font.size"]}
