"""Rule engine_figures: report pictures of the engine map (fuel, BSFC, operating area, max torque)."""

import json
import logging

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from pipeline.kit import load_kit  # noqa: E402
from pipeline.provenance import write_png, write_provenance  # noqa: E402
from pipeline.readers import read  # noqa: E402
from pipeline.workflow import run  # noqa: E402

log = logging.getLogger("engine_figures")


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


def _extras(events):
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


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    df, meta = read(kit, "engine_map")
    wot, wmeta = read(kit, "wot_dyno")
    with open(smk.input.prov, encoding="utf-8") as f:
        events = json.load(f)["events"]
    extra = _extras(events)
    inputs = {"engine": smk.input.nc, "engine_prov": smk.input.prov, "engine_map": meta["file"],
              "wot_dyno": wmeta["file"]}
    with xr.open_dataset(smk.input.nc, engine="netcdf4") as ds:
        ds = ds.load()
    s, t = ds["speed_rpm"].values, ds["torque_Nm"].values
    name = kit.config.name
    fuel_name = ds.attrs["fuel_name"]
    tmax = ds["max_torque_Nm"].values
    tmot = ds["motoring_torque_Nm"].values

    # 1. fuel map with the measured points
    fig, ax = plt.subplots(figsize=(8, 6.2))
    cf = ax.contourf(s, t, ds["fuel_g_per_s"].values.T, levels=20, cmap="viridis")
    _clip(ax, cf, s, tmot, tmax)
    fig.colorbar(cf, ax=ax, label=f"fuel [g/s], {fuel_name}")
    _curves(ax, ds)
    _points(ax, df, extra["dropped"], extra)
    _legend(fig, ax)
    _finish(ax, ds, f"{name}: gridded fuel map with the measured points")
    write_png(smk.output.fuel, fig)
    write_provenance(smk.output.fuel, rule=smk.rule, function="workflow/scripts/engine_figures.py", inputs=inputs)

    # 2. BSFC with contours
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
    fig.colorbar(cf, ax=ax, label=f"BSFC [g/kWh], {fuel_name}")
    ax.plot(ds.attrs["min_bsfc_speed_rpm"], ds.attrs["min_bsfc_torque_Nm"], "*", color="w", mec="k", ms=12,
            label=f"min {bmin:.1f} g/kWh ({ds.attrs['min_bsfc_map_fuel_g_per_kWh']:.1f} in "
            f"{ds.attrs['map_fuel_name']}; efficiency {ds.attrs['peak_efficiency']:.1%})")
    _curves(ax, ds)
    _legend(fig, ax, ncol=3)
    _finish(ax, ds, f"{name}: BSFC")
    ax.set_ylim(0, t[-1])
    write_png(smk.output.bsfc, fig)
    write_provenance(smk.output.bsfc, rule=smk.rule, function="workflow/scripts/engine_figures.py", inputs=inputs)

    # 3. operating area inside the full table
    fig, ax = plt.subplots(figsize=(8, 6.2))
    ax.fill_between(s, ds["motoring_torque_Nm"].values, ds["max_torque_Nm"].values, color="C0", alpha=0.2,
                    label="operating area (motoring to max torque)")
    ax.add_patch(plt.Rectangle((s[0], t[0]), s[-1] - s[0], t[-1] - t[0], fill=False, ec="k", lw=1.5,
                               label=f"table {len(s)} x {len(t)} nodes"))
    firing = df.loc[df["kind"].astype(str) != "motoring", ["speed_rpm", "torque_Nm"]].to_numpy(float)
    hull = ConvexHull(firing / np.ptp(firing, axis=0))
    hv = np.r_[hull.vertices, hull.vertices[:1]]
    ax.plot(firing[hv, 0], firing[hv, 1], "-", color="C2", lw=1, label="hull of the measured points")
    if extra["edge"]:
        ax.plot(*zip(*extra["edge"]), "s", color="C1", ms=4, ls="none", label="edge points (surface fit)")
    _curves(ax, ds)
    _points(ax, df, extra["dropped"], extra)
    _legend(fig, ax)
    _finish(ax, ds, f"{name}: operating area inside the full table")
    write_png(smk.output.area, fig)
    write_provenance(smk.output.area, rule=smk.rule, function="workflow/scripts/engine_figures.py", inputs=inputs)

    # 4. old and new max-torque curves
    fig, ax = plt.subplots(figsize=(8, 4.8))
    fl = df.loc[df["kind"].astype(str) == "full_load"].sort_values("speed_rpm")
    ax.plot(fl["speed_rpm"], fl["torque_Nm"], "o-", color="0.5", ms=4, label="old: engine-dyno full load")
    d = fl.index.isin(extra["dropped"])
    if d.any():
        ax.plot(fl.loc[d, "speed_rpm"], fl.loc[d, "torque_Nm"], "x", color="C3", ms=8, mew=2,
                label="dropped: throttle below the car's full load")
    ax.plot(wot["engine_speed_rpm"], wot["engine_torque_Nm"], "^", color="C2", ms=6, mec="k", ls="none",
            label="chassis dyno, full pedal")
    ax.plot(s, ds["max_torque_Nm"].values, "k-", lw=1.6, label="new max torque (on the grid)")
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("brake torque [Nm]")
    ax.set_title(f"{name}: max torque, old and new (peak {ds.attrs['peak_torque_Nm']:.0f} Nm, "
                 f"{ds.attrs['peak_power_kW']:.0f} kW)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    write_png(smk.output.max_torque, fig)
    write_provenance(smk.output.max_torque, rule=smk.rule, function="workflow/scripts/engine_figures.py",
                     inputs=inputs)
    log.info("wrote 4 engine figures")


run(snakemake, main)  # noqa: F821
