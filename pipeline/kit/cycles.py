"""Drive schedules: EPA's published 1 Hz files, fetched or mirrored, and checked.

The standard schedules are not part of any kit and the project never commits
them. :func:`obtain` downloads EPA's text file (or reads a local mirror folder
of ``udds.csv, hwfet.csv, us06.csv, la92.csv`` as ``time_s,speed_mph``),
checks it against what EPA publishes about it (sample count, distance) and
returns it as a ``time_s, speed_mph`` table.

References
----------
US EPA, Dynamometer Drive Schedules (uddscol.txt, hwycol.txt, us06col.txt,
la92dds.txt); 40 CFR Part 86 Appendix I.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import urllib.request
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError

EPA_BASE_URL = "https://www.epa.gov/sites/default/files/2015-10/"


@dataclasses.dataclass(frozen=True)
class Schedule:
    """What EPA publishes about one schedule."""

    name: str
    epa_file: str
    samples: int  # 1 Hz samples including t = 0
    distance_mi: float  # EPA's stated distance

    @property
    def url(self) -> str:
        return EPA_BASE_URL + self.epa_file


SCHEDULES = {
    "udds": Schedule("udds", "uddscol.txt", 1370, 7.45),
    "hwfet": Schedule("hwfet", "hwycol.txt", 766, 10.26),
    "us06": Schedule("us06", "us06col.txt", 601, 8.01),
    "la92": Schedule("la92", "la92dds.txt", 1436, 9.82),
}

#: relative distance tolerance of the check
DISTANCE_TOLERANCE = 0.001


def distance_mi(time_s, speed_mph) -> float:
    """Trapezoidal distance [mi] of a speed trace [s, mph]."""
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(speed_mph, dtype=float)
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)) / 3600.0)


def parse_epa_text(text: str, source: str) -> pd.DataFrame:
    """Parse an EPA schedule text file: header lines, then ``time<TAB>speed`` rows.

    Lines that are not two numbers (EPA's title and column-name lines) are
    skipped; at least one numeric row must follow them.
    """
    rows = []
    for line in text.splitlines():
        parts = line.replace(",", " ").split()
        if len(parts) < 2:
            continue
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except ValueError:
            if rows:
                raise PipelineError(source, f"a number pair on every data line, found {line.strip()!r}") from None
    if not rows:
        raise PipelineError(source, "an EPA schedule (time and speed columns), found no numeric rows")
    return pd.DataFrame(rows, columns=["time_s", "speed_mph"])


def read_mirror(path: str | Path) -> pd.DataFrame:
    """Read a mirrored schedule ``<name>.csv`` with columns ``time_s,speed_mph``."""
    from pipeline.kit.readers import read_csv  # local import: readers imports the kit models

    df, _ = read_csv(path, "cycle")
    return df[["time_s", "speed_mph"]].reset_index(drop=True)


def check_schedule(schedule: Schedule, df: pd.DataFrame, source: str) -> dict:
    """Check a schedule against EPA's sample count and distance.

    Returns
    -------
    dict
        ``samples``, ``distance_mi``, ``expected_distance_mi``, ``distance_error_pct``.

    Raises
    ------
    PipelineError
        On a wrong sample count or a distance off by more than 0.1 %.
    """
    n = len(df)
    if n != schedule.samples:
        raise PipelineError(source, f"{schedule.name}: {schedule.samples} samples at 1 Hz (EPA), found {n}")
    t = df["time_s"].to_numpy()
    if t[0] != 0 or np.any(np.abs(np.diff(t) - 1.0) > 1e-9):
        raise PipelineError(source, f"{schedule.name}: 1 Hz samples from t = 0 s")
    d = distance_mi(t, df["speed_mph"])
    err = d / schedule.distance_mi - 1.0
    if abs(err) > DISTANCE_TOLERANCE:
        raise PipelineError(source, f"{schedule.name}: distance {schedule.distance_mi} mi within 0.1 % (EPA), "
                                    f"found {d:.4f} mi ({100 * err:+.3f} %)")
    return {"samples": n, "distance_mi": d, "expected_distance_mi": schedule.distance_mi,
            "distance_error_pct": 100.0 * err}


def obtain(name: str, mirror: str | Path | None = None, timeout_s: float = 60.0):
    """Get one standard schedule from a mirror folder or from EPA.

    Parameters
    ----------
    name : str
        ``udds``, ``hwfet``, ``us06`` or ``la92``.
    mirror : path, optional
        Folder holding ``<name>.csv`` (``time_s,speed_mph``); replaces the download.
    timeout_s : float
        Download time-out [s].

    Returns
    -------
    data : DataFrame
        ``time_s``, ``speed_mph``.
    origin : dict
        ``kind`` (``mirror`` or ``download``), ``location``, ``sha256`` of the
        bytes read, and the check figures.
    """
    if name not in SCHEDULES:
        raise KitError("vehicle.yaml", f"an EPA schedule name ({', '.join(SCHEDULES)}) or a kit file",
                       column=f"cycles.{name}", found=name)
    schedule = SCHEDULES[name]
    if mirror is not None:
        path = Path(mirror) / f"{name}.csv"
        if not path.is_file():
            raise PipelineError(path, f"the mirrored {name} schedule (time_s,speed_mph) in the mirror folder "
                                      f"{Path(mirror).as_posix()}; no such file")
        raw = path.read_bytes()
        df = read_mirror(path)
        origin = {"kind": "mirror", "location": path.as_posix()}
        source = path.as_posix()
    else:
        try:
            with urllib.request.urlopen(schedule.url, timeout=timeout_s) as r:
                raw = r.read()
        except OSError as e:
            raise PipelineError(schedule.url, f"a download of EPA's {name} schedule; failed ({e}). "
                                              "Set a mirror folder (config cycles_mirror) to work offline") from None
        df = parse_epa_text(raw.decode("latin-1"), schedule.url)
        origin = {"kind": "download", "location": schedule.url}
        source = schedule.url
    origin["sha256"] = hashlib.sha256(raw).hexdigest()
    origin.update(check_schedule(schedule, df, source))
    return df, origin


def to_csv_text(df: pd.DataFrame) -> str:
    """The cached schedule's bytes: ``time_s,speed_mph``, integer seconds, 0.1 mph."""
    buf = io.StringIO()
    out = pd.DataFrame({"time_s": df["time_s"].round().astype(int), "speed_mph": df["speed_mph"].round(4)})
    out.to_csv(buf, index=False, lineterminator="\n", float_format="%.10g")
    return buf.getvalue()
