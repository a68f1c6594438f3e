"""The derived inputs' figures: one function per picture, each returning a matplotlib figure.

Every figure of ``derived/<vehicle>/figures/`` is drawn here; the rule scripts
only gather the data, call one function and write the PNG
(:func:`pipeline.provenance.write_png`). The report's own charts (traces,
errors, energy) are in ``reporting/figures.py``.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.units import MPH_TO_MPS  # noqa: E402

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


# ----------------------------------------------------------------------------
# engine (rule engine_figures, engine_inertia)


def _curves(ax, ds):
    s = ds["speed_rpm"].values
    ax.plot(s, ds["max_torque_Nm"].values, "k-", lw=1.6, label="max torque (new)")
    ax.plot(s, ds["motoring_torque_Nm"].values, "k--", lw=1.2, label="motoring torque")


def _points(ax, df, dropped_lines, extra):
    kinds = df["kind"].astype(str)
    kept = ~df.index.isin(dropped_lines)
    for kind, marker, label in (("map", "o", "map points"), ("full_load", "s", "full-load points")):
        m = (kinds == kind).to_numpy() & kept
        ax.plot(df.loc[m, "speed_rpm"], df.loc[m, "torque_Nm"], marker, ms=3, mfc="w", mec="k", mew=0.6, ls="none",
                label=label)
    d = df.index.isin(dropped_lines)
    if d.any():
        ax.plot(df.loc[d, "speed_rpm"], df.loc[d, "torque_Nm"], "x", color="C3", ms=6, mew=1.5, ls="none",
                label="dropped (derated)")
    if extra["idle"]:
        ax.plot(*zip(*extra["idle"]), "*", color="C1", ms=11, mec="k", ls="none", label="idle point")
    if extra["max_torque"]:
        ax.plot(*zip(*extra["max_torque"]), "^", color="C2", ms=5, mec="k", ls="none",
                label="added at new max torque")


def engine_figure_marks(events: list[dict]) -> dict:
    """Points the engine figures mark, from the events of ``engine.nc``'s provenance record."""
    out = {"idle": [], "max_torque": [], "edge": [], "dropped": []}
    for e in events:
        d = e.get("data") or {}
        if e["action"] == "added" and e["what"].startswith("idle point"):
            out["idle"].append((d["speed_rpm"], d["torque_Nm"]))
        elif e["action"] == "extrapolated" and e["what"].startswith("max-torque point"):
            out["max_torque"].append((d["speed_rpm"], d["torque_Nm"]))
        elif e["action"] == "estimated":
            out["edge"] += list(zip(d["speed_rpm"], d["torque_Nm"]))
        elif e["action"] == "dropped" and "line" in d:
            out["dropped"].append(d["line"])
    return out


def _clip(ax, artist, speed_rpm, lower_Nm, upper_Nm):
    """Show a contour plot only between two torque curves (the operating area)."""
    from matplotlib.patches import Polygon

    poly = Polygon(np.c_[np.r_[speed_rpm, speed_rpm[::-1]], np.r_[upper_Nm, lower_Nm[::-1]]], closed=True,
                   fc="none", ec="none", transform=ax.transData)
    ax.add_patch(poly)
    artist.set_clip_path(poly)
    return poly


def _legend(fig, ax, ncol=4):
    """Legend below the axes, clear of the map."""
    fig.subplots_adjust(bottom=0.25)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=ncol, frameon=False)


def _finish(ax, ds, title):
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("brake torque [Nm]")
    ax.set_title(title, fontsize=10)
    ax.set_xlim(ds["speed_rpm"].values[0], ds["speed_rpm"].values[-1])
    ax.set_ylim(ds["torque_Nm"].values[0], ds["torque_Nm"].values[-1])
    ax.grid(alpha=0.25)


def engine_fuel_map_figure(ds, map_df, marks: dict, name: str):
    """Gridded fuel map (operating area) with the measured points; ``marks`` from :func:`engine_figure_marks`."""
    s, t = ds["speed_rpm"].values, ds["torque_Nm"].values
    tmax = ds["max_torque_Nm"].values
    tmot = ds["motoring_torque_Nm"].values
    fig, ax = plt.subplots(figsize=(8, 6.2))
    cf = ax.contourf(s, t, ds["fuel_g_per_s"].values.T, levels=20, cmap="viridis")
    _clip(ax, cf, s, tmot, tmax)
    fig.colorbar(cf, ax=ax, label=f"fuel [g/s], {ds.attrs['fuel_name']}")
    _curves(ax, ds)
    _points(ax, map_df, marks["dropped"], marks)
    _legend(fig, ax)
    _finish(ax, ds, f"{name}: gridded fuel map with the measured points")
    return fig


def engine_bsfc_figure(ds, name: str):
    """BSFC over the operating area with contour lines and the minimum marked."""
    s, t = ds["speed_rpm"].values, ds["torque_Nm"].values
    tmax = ds["max_torque_Nm"].values
    fig, ax = plt.subplots(figsize=(8, 6.2))
    b = ds["bsfc_g_per_kWh"].values
    bmin = float(ds.attrs["min_bsfc_g_per_kWh"])
    b0 = 5 * np.floor(bmin / 5)
    lines = np.r_[np.arange(b0 + 5, b0 + 30, 5), np.arange(b0 + 30, b0 + 100, 10), np.arange(b0 + 100, 2 * bmin, 50)]
    cf = ax.contourf(s, t, b.T, levels=np.linspace(bmin, 2 * bmin, 21), cmap="viridis_r", extend="max")
    # lines from the operating area only (one torque step of slack; the clip trims it), so no label
    # lands above max torque
    step = float(t[1] - t[0])
    b_lines = np.where(t[None, :] <= tmax[:, None] + step, b, np.nan)
    cs = ax.contour(s, t, b_lines.T, levels=lines, colors="k", linewidths=0.5)
    _clip(ax, cf, s, np.zeros_like(tmax), tmax)
    _clip(ax, cs, s, np.zeros_like(tmax), tmax)
    ax.clabel(cs, fmt="%.0f", fontsize=7)
    fig.colorbar(cf, ax=ax, label=f"BSFC [g/kWh], {ds.attrs['fuel_name']}")
    ax.plot(ds.attrs["min_bsfc_speed_rpm"], ds.attrs["min_bsfc_torque_Nm"], "*", color="w", mec="k", ms=12,
            label=f"min {bmin:.1f} g/kWh ({ds.attrs['min_bsfc_map_fuel_g_per_kWh']:.1f} in "
            f"{ds.attrs['map_fuel_name']}; efficiency {ds.attrs['peak_efficiency']:.1%})")
    _curves(ax, ds)
    _legend(fig, ax, ncol=3)
    _finish(ax, ds, f"{name}: BSFC")
    ax.set_ylim(0, t[-1])
    return fig


def engine_operating_area_figure(ds, map_df, marks: dict, name: str):
    """The operating area, the hull of the measured points and the edge points inside the full table."""
    from scipy.spatial import ConvexHull

    s, t = ds["speed_rpm"].values, ds["torque_Nm"].values
    fig, ax = plt.subplots(figsize=(8, 6.2))
    ax.fill_between(s, ds["motoring_torque_Nm"].values, ds["max_torque_Nm"].values, color="C0", alpha=0.2,
                    label="operating area (motoring to max torque)")
    ax.add_patch(plt.Rectangle((s[0], t[0]), s[-1] - s[0], t[-1] - t[0], fill=False, ec="k", lw=1.5,
                               label=f"table {len(s)} x {len(t)} nodes"))
    firing = map_df.loc[map_df["kind"].astype(str) != "motoring", ["speed_rpm", "torque_Nm"]].to_numpy(float)
    hull = ConvexHull(firing / np.ptp(firing, axis=0))
    hv = np.r_[hull.vertices, hull.vertices[:1]]
    ax.plot(firing[hv, 0], firing[hv, 1], "-", color="C2", lw=1, label="hull of the measured points")
    if marks["edge"]:
        ax.plot(*zip(*marks["edge"]), "s", color="C1", ms=4, ls="none", label="edge points (surface fit)")
    _curves(ax, ds)
    _points(ax, map_df, marks["dropped"], marks)
    _legend(fig, ax)
    _finish(ax, ds, f"{name}: operating area inside the full table")
    return fig


def engine_max_torque_figure(ds, map_df, wot_df, marks: dict, name: str):
    """Old (engine-dyno full load) and new (chassis-dyno corrected) max-torque curves."""
    s = ds["speed_rpm"].values
    fig, ax = plt.subplots(figsize=(8, 4.8))
    fl = map_df.loc[map_df["kind"].astype(str) == "full_load"].sort_values("speed_rpm")
    ax.plot(fl["speed_rpm"], fl["torque_Nm"], "o-", color="0.5", ms=4, label="old: engine-dyno full load")
    d = fl.index.isin(marks["dropped"])
    if d.any():
        ax.plot(fl.loc[d, "speed_rpm"], fl.loc[d, "torque_Nm"], "x", color="C3", ms=8, mew=2,
                label="dropped: throttle below the car's full load")
    ax.plot(wot_df["engine_speed_rpm"], wot_df["engine_torque_Nm"], "^", color="C2", ms=6, mec="k", ls="none",
            label="chassis dyno, full pedal")
    ax.plot(s, ds["max_torque_Nm"].values, "k-", lw=1.6, label="new max torque (on the grid)")
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("brake torque [Nm]")
    ax.set_title(f"{name}: max torque, old and new (peak {ds.attrs['peak_torque_Nm']:.0f} Nm, "
                 f"{ds.attrs['peak_power_kW']:.0f} kW)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def spindown_figure(time_s, speed_rpm, torque_Nm, fit_window: slice, simulated_rpm, inertia_kgm2: float,
                    end_speed_rpm: float, name: str):
    """Logged spin-down speed, the fitted inertia's simulation over ``fit_window``, and the CAN torque."""
    t, n, q, w, sim, end_rpm = time_s, speed_rpm, torque_Nm, fit_window, simulated_rpm, end_speed_rpm
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, height_ratios=(3, 1.4))
    ax.plot(t, n, ".", ms=2.5, color="0.5", label="logged speed")
    ax.plot(t[w], sim, "-", color="C3", lw=1.5, label=f"simulated, J = {inertia_kgm2:.4f} kg·m²")
    ax.axhline(end_rpm, color="k", ls=":", lw=1)
    ax.text(t[-1], end_rpm, f" {end_rpm:g} rpm (fit end)", va="bottom", ha="right", fontsize=8)
    ax.set_ylabel("engine speed [rpm]")
    ax.set_title(f"{name}: ignition-off spin-down in park")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax2.plot(t, q, "-", color="C0", lw=1)
    ax2.set_ylabel("CAN torque [Nm]")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    ax2.set_xlim(t[0], t[-1])
    fig.tight_layout()
    return fig


# ----------------------------------------------------------------------------
# driveline (rules driveline_*)


def converter_figure(ds, stand_df, name: str):
    """K factor (normalised) and torque ratio against speed ratio, drive and back-drive, with the stand points."""
    from pipeline.derive.torque_converter import k_factor

    df = stand_df
    sr = ds["speed_ratio"].to_numpy()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    tested = ds["tested"].to_numpy() == 1
    a1.plot(sr, ds["k_factor_norm"], "-", color="0.3", label="model (extrapolated / added)")
    a1.plot(sr[tested], ds["k_factor_norm"][tested], "-", color="C0", lw=2.5, label="model (tested range)")
    a1.plot(df["speed_ratio"], k_factor(df["input_speed_rpm"], df["input_torque_Nm"]) / ds.attrs["stall_k_factor"],
            "o", ms=3, color="C3", label="stand points")
    a1.axvline(1.0, color="k", lw=0.5)
    a1.set_yscale("log")
    a1.set_xlabel("speed ratio [-] (> 1 back-drive)")
    a1.set_ylabel("K / K at stall [-]")
    a1.set_title(f"K factor (stall K {ds.attrs['stall_k_factor']:.1f} rpm/√Nm)")
    a1.legend(fontsize=7)
    a2.plot(sr, ds["torque_ratio"], "-", color="0.3")
    a2.plot(sr[tested], ds["torque_ratio"][tested], "-", color="C0", lw=2.5)
    a2.plot(df["speed_ratio"], df["output_torque_Nm"] / df["input_torque_Nm"], "o", ms=3, color="C3")
    a2.axvline(1.0, color="k", lw=0.5)
    a2.set_xlabel("speed ratio [-] (> 1 back-drive)")
    a2.set_ylabel("torque ratio [-]")
    a2.set_title("torque ratio")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.suptitle(f"{name}: torque converter, drive and back-drive")
    fig.tight_layout()
    return fig


def gear_efficiency_figure(ds, points, oil_temp_C: float, name: str):
    """Gear efficiency against input torque at up to four tested speeds, per gear (dotted: extrapolated)."""
    from pipeline.derive.transmission import setpoints

    th = oil_temp_C
    n_gears = ds.sizes["gear"]
    fig, axes = gear_grid(n_gears)
    n_tested = setpoints(points["input_speed_rpm"], rel_tol=0.03, abs_tol=20.0)[0]
    show = n_tested[np.linspace(0, n_tested.size - 1, min(4, n_tested.size)).round().astype(int)]
    show = ds.input_speed_rpm.sel(input_speed_rpm=show, method="nearest").to_numpy()
    cmap = plt.get_cmap("viridis")
    for gi, g in enumerate(ds.gear.values):
        ax = axes.flat[gi]
        sl = ds.gear_efficiency.sel(gear=g, oil_temp_C=th)
        ex = ds.gear_efficiency_extrapolated.sel(gear=g, oil_temp_C=th)
        for k, n in enumerate(show):
            c = cmap(k / max(len(show) - 1, 1))
            y = sl.sel(input_speed_rpm=n).to_numpy()
            m = ex.sel(input_speed_rpm=n).to_numpy() == 1
            x = ds.input_torque_Nm.to_numpy()
            ax.plot(x, np.where(m, np.nan, y), "-", color=c, lw=2, label=f"{n:g} rpm")
            ax.plot(x, np.where(m, y, np.nan), ":", color=c, lw=1.2)
            p = points.loc[(points.gear == g) & (np.abs(points.oil_temp_C - th) <= 3.0)
                           & (np.abs(points.input_speed_rpm - n) <= max(20.0, 0.03 * n))]
            ax.plot(p.input_torque_Nm, p.gear_efficiency, "o", ms=3, color=c)
        ax.set_title(f"gear {g} ({float(ds.gear_ratio.sel(gear=g)):.3f})", fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_ylim(max(0.5, float(sl.min()) - 0.02), 1.0)
    axes.flat[0].legend(fontsize=7)
    finish_gear_grid(fig, axes, n_gears, xlabel="input torque [Nm]", ylabel="gear efficiency [-]",
                     title=f"{name}: gear efficiency at {th:g} °C (dotted: extrapolated; dots: stand)")
    return fig


def spin_loss_figure(ds, spin, oil_temp_C: float, name: str):
    """Spin loss against input speed at the tested line pressures, per gear, with the pump loss dashed."""
    from pipeline.derive.transmission import setpoints

    th = oil_temp_C
    n_gears = ds.sizes["gear"]
    fig, axes = gear_grid(n_gears)
    p_tested = ds.line_pressure_bar.sel(line_pressure_bar=setpoints(spin["line_pressure_bar"], abs_tol=0.3)[0],
                                        method="nearest").to_numpy()
    for gi, g in enumerate(ds.gear.values):
        ax = axes.flat[gi]
        for k, p in enumerate(p_tested):
            c = f"C{k}"
            ax.plot(ds.input_speed_rpm, ds.spin_loss_Nm.sel(gear=g, oil_temp_C=th, line_pressure_bar=p), "-", color=c,
                    label=f"{p:g} bar")
            ax.plot(ds.input_speed_rpm, ds.pump_loss_Nm.sel(oil_temp_C=th, line_pressure_bar=p), "--", color=c, lw=0.8)
            s = spin.loc[(spin.gear == g) & (np.abs(spin.oil_temp_C - th) <= 3.0)
                         & (np.abs(spin.line_pressure_bar - p) <= 0.3)]
            ax.plot(s.input_speed_rpm, s.loss_torque_Nm, "o", ms=3, color=c)
        ax.set_title(f"gear {g}", fontsize=9)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    finish_gear_grid(fig, axes, n_gears, xlabel="input speed [rpm]", ylabel="spin loss [Nm]",
                     title=f"{name}: spin loss at {th:g} °C (dashed: pump loss; dots: stand)")
    return fig


def line_pressure_figure(df, lp: dict, n_gears: int, name: str):
    """Logged line pressure against engine torque per gear, the fitted breakpoints and the braked-stop level."""
    from pipeline.derive.line_pressure import braked_stop_mask, pressure_for_gear

    fig, axes = gear_grid(n_gears)
    stop = braked_stop_mask(df["gear"], df["brake"], df["engine_torque_Nm"])
    for g in range(1, n_gears + 1):
        ax = axes.flat[g - 1]
        sel = (df["gear"] == g) & ~stop
        ax.plot(df.loc[sel, "engine_torque_Nm"], df.loc[sel, "line_pressure_bar"], ".", ms=1, alpha=0.3, color="0.5",
                label="logged")
        c = lp[str(g)]
        x = np.linspace(df["engine_torque_Nm"].min(), df["engine_torque_Nm"].max(), 200)
        ax.plot(x, pressure_for_gear(lp, g, x), "-", color="C0", lw=2)
        ax.plot(c["engine_torque_Nm"], c["line_pressure_bar"], "o", color="C0", ms=4)
        if g == 1 and stop.any():
            ax.plot(df.loc[stop, "engine_torque_Nm"], df.loc[stop, "line_pressure_bar"], ".", ms=1, color="C3", alpha=0.3)
            ax.axhline(lp["brake_at_stop_bar"], color="C3", ls="--", lw=1, label="braked stop")
            ax.legend(fontsize=7)
        ax.set_title(f"gear {g}", fontsize=9)
        ax.grid(alpha=0.3)
    finish_gear_grid(fig, axes, n_gears, xlabel="engine torque [Nm]", ylabel="line pressure [bar]",
                     title=f"{name}: line pressure, logged points and fit")
    return fig


def coastdown_figure(coast, road_load: dict, fits: dict, spin_force_N, oil_temp_C: float, name: str):
    """Measured coastdown in drive against the model with the target and the adjusted road load, per test weight.

    ``road_load`` is the ``road_load`` block of ``parts/road_load.json``; ``fits`` and ``spin_force_N`` as
    :func:`pipeline.derive.road_load.road_load_part` used them.
    """
    from pipeline.derive.road_load import simulate_coastdown, split_runs

    force, oil = spin_force_N, oil_temp_C
    names = sorted(fits)
    fig, axes = plt.subplots(2, len(names), figsize=(max(8, 6 * len(names)), 6), sharex="col", squeeze=False)
    for j, test_weight in enumerate(names):
        sel = coast.loc[coast["test_weight"].astype(str) == test_weight]
        run_no = None
        if "run" in sel.columns:
            sel = sel.sort_values(["run", "time_s"], kind="stable")
            run_no = sel["run"].to_numpy()
        t = sel["time_s"].to_numpy(float)
        v = sel["vehicle_speed_mph"].to_numpy(float) * MPH_TO_MPS
        g = sel["gear"].to_numpy(int)
        e = road_load[test_weight]
        mass = fits[test_weight]["mass_kg"]
        ax, axr = axes[0, j], axes[1, j]
        for k, run in enumerate(split_runs(t, run_no)):
            ax.plot(t[run], v[run] / MPH_TO_MPS, ".", ms=1.5, color="0.4", label="measured (drive)" if k == 0 else None)
            for key, c, lab in (("target_N", "C3", "model, target A B C"), ("adjusted_N", "C0", "model, adjusted")):
                sim = simulate_coastdown(t[run], v[run][0], mass, *e[key], gear=g[run], spin_force_N=force,
                                         max_step_s=0.25)
                ax.plot(t[run], sim / MPH_TO_MPS, "-", color=c, lw=1.2, label=lab if k == 0 else None)
                axr.plot(t[run], (sim - v[run]) / MPH_TO_MPS, "-", color=c, lw=1, label=lab if k == 0 else None)
        ax.set_ylabel("vehicle speed [mph]")
        ax.set_title(f"{test_weight}: dA {e['offset_N'][0]:.2f} N, dB {e['offset_N'][1]:.3f} N/(m/s)", fontsize=9)
        ax.legend(fontsize=7)
        axr.axhline(0, color="k", lw=0.5)
        axr.set_xlabel("time [s]")
        axr.set_ylabel("model - measured [mph]")
        for a in (ax, axr):
            a.grid(alpha=0.3)
    fig.suptitle(f"{name}: coastdown in drive, measured and modelled (spin losses at {oil:g} °C)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def shift_table_figure(table: dict, n_gears: int, name: str):
    """Up- (solid) and down-shift (dashed) lines, pedal against vehicle speed, coloured by gear."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cmap = plt.get_cmap("viridis")
    n = n_gears
    for d, style in (("up", "-"), ("down", "--")):
        for g, c in table[d].items():
            to = int(g) + (1 if d == "up" else -1)
            ax.plot(c["vehicle_speed_mph"], c["pedal_pct"], style, marker="o", ms=3,
                    color=cmap((min(int(g), to) - 1) / max(n - 1, 1)), label=f"{g}→{to}")
    ax.set_xlabel("vehicle speed [mph]")
    ax.set_ylabel("pedal [%]")
    ax.set_title(f"{name}: shift table (solid up, dashed down)")
    ax.legend(ncol=2, fontsize=7)
    ax.grid(alpha=0.3)
    return fig
