"""Audit trail: a provenance record beside every derived file.

Every file the pipeline writes under ``derived/`` gets a sibling
``<name>.prov.json`` holding the raw inputs with their SHA-256, the rule and
its parameters, the function that made the file, the code version (git
commit plus a hash of the pipeline's own source), the package versions, and
every point that was dropped, added or extrapolated, with the reason.

The record has no timestamp, keys are sorted and floats are written by
``repr``, so the same inputs and code give the same bytes.

Writes are atomic: the content goes to a temporary name in the same folder
and is renamed over the target only when complete, so an interrupted run
never leaves a half-written file.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.metadata
import json
import math
import os
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from simulate.files import atomic_path  # noqa: F401  (re-exported: the pipeline's writers and scripts)

PACKAGES = ("numpy", "pandas", "scipy", "xarray", "netCDF4", "pydantic", "matplotlib", "snakemake")
ROOT = Path(__file__).resolve().parent.parent

Action = Literal["dropped", "added", "extrapolated", "replaced", "estimated"]


@dataclasses.dataclass(frozen=True)
class Event:
    """One point (or group of points) the derivation did not take as measured.

    Parameters
    ----------
    action : {"dropped", "added", "extrapolated", "replaced", "estimated"}
        What happened to it.
    what : str
        Which point(s), in words a user can find in the raw file
        (``"engine_map.csv line 57 (5600 rpm, 231 Nm)"``).
    reason : str
        Why.
    data : dict, optional
        The numbers involved, JSON-serialisable.
    """

    action: Action
    what: str
    reason: str
    data: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"action": self.action, "what": self.what, "reason": self.reason, "data": dict(self.data)}


def sha256_file(path: str | Path) -> str:
    """SHA-256 hex digest of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def code_version() -> dict[str, Any]:
    """Git commit of the project and a SHA-256 over its code.

    The code hash covers every ``*.py`` under ``pipeline/``, ``simulate/`` and
    ``workflow/`` (sorted by path), so a record also pins code that was edited
    but not committed.
    """
    return {"git_commit": _git("rev-parse", "HEAD") or "unknown", "code_sha256": _code_sha256()}


#: the last code hash and the files' (path, modification time [ns], size) it was taken over
_CODE_HASH: dict[str, Any] = {}


def _code_sha256() -> str:
    # a job writes several records and Snakemake's process runs many jobs: the files are read and
    # hashed again only when one of them was added, removed or touched since the last hash (their
    # modification time and size, as git's index and make judge a file changed; 11.7 ms a record
    # before, 5.4 ms with the listing and the stat, the git call 2 ms of it)
    stamp = tuple((rel, st.st_mtime_ns, st.st_size) for rel in _code_files() for st in [os.stat(ROOT / rel)])
    if _CODE_HASH.get("stamp") != stamp:
        h = hashlib.sha256()
        for rel, _, _ in stamp:
            h.update(rel.encode())
            h.update((ROOT / rel).read_bytes())
        _CODE_HASH.update(stamp=stamp, digest=h.hexdigest())
    return _CODE_HASH["digest"]


def _code_files() -> list[str]:
    """Every ``*.py`` under ``pipeline/``, ``simulate/`` and ``workflow/`` (``__pycache__`` left out), as
    paths relative to the project in the order of ``sorted(Path(sub).rglob("*.py"))``: by path parts."""
    out = []
    for sub in ("pipeline", "simulate", "workflow"):
        found = []
        for folder, dirs, names in os.walk(ROOT / sub):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            rel = Path(folder).relative_to(ROOT).as_posix()
            found += [f"{rel}/{n}" for n in names if n.endswith(".py")]
        out += sorted(found, key=lambda r: r.split("/"))
    return out


def package_versions() -> dict[str, str]:
    """Installed versions of the packages the derivations rely on (a new dict each call)."""
    return dict(_package_versions())


@functools.cache
def _package_versions() -> tuple[tuple[str, str], ...]:
    # read once per process: parsing every package's metadata took about 20 ms a record, and a
    # job in Snakemake's process writes several; a package is not reinstalled under a running
    # process, whose imported modules are what ran anyway
    out = []
    for name in PACKAGES:
        try:
            out.append((name, importlib.metadata.version(name)))
        except importlib.metadata.PackageNotFoundError:
            out.append((name, "not installed"))
    return tuple(out)


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, paths and dataclasses for ``json``.

    Non-finite floats become ``None`` (JSON has no NaN).
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return to_jsonable(dataclasses.asdict(obj))
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, Path):
        return obj.as_posix()
    if hasattr(obj, "model_dump"):
        return to_jsonable(obj.model_dump())
    return obj


def dumps(obj: Any) -> str:
    """Deterministic JSON text: sorted keys, 2-space indent, trailing newline."""
    return json.dumps(to_jsonable(obj), sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def write_text(path: str | Path, text: str) -> None:
    """Write text atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json(path: str | Path, obj: Any) -> None:
    """Write deterministic JSON atomically."""
    write_text(path, dumps(obj))


def write_netcdf(path: str | Path, ds) -> None:
    """Write an xarray Dataset as netCDF-4 (engine ``netcdf4``) atomically.

    The netCDF-4 library does not store creation times, so the bytes depend
    only on the content.
    """
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")


def write_png(path: str | Path, fig) -> None:
    """Save a matplotlib figure as PNG atomically, with fixed metadata."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)


def provenance_path(path: str | Path) -> Path:
    """The provenance record's path for a derived file: ``<name>.prov.json``."""
    path = Path(path)
    return path.with_name(path.name + ".prov.json")


def _rel(p: str | Path) -> str:
    """A path as a record shows it, the same wherever the project or the file sits.

    Inside the project: relative to it (``raw/fev/malibu/engine_map.csv``);
    inside the working folder: relative to that; anywhere else: absolute. A
    ``../..`` path relative to the project would change with the folder the
    clone sits in.
    """
    path = Path(p).resolve()
    for base in (ROOT, Path.cwd().resolve()):
        if path.is_relative_to(base):
            return path.relative_to(base).as_posix()
    return path.as_posix()


#: lab column names and units (and extra columns) of each kit file read in this process, by resolved path
_KIT_COLUMNS: dict[Path, dict[str, Any]] = {}


def note_kit_columns(path: str | Path, columns: Mapping[str, Any]) -> None:
    """Remember what a kit file's columns were in the lab's own words, for the records of what reads it.

    Called by the kit reader; :func:`record` adds the note to the file's entry,
    so a mapped column shows its lab name and unit and extra columns are kept
    in the audit trail. An empty note (a file in our own names) adds nothing.
    """
    key = Path(path).resolve()
    if columns:
        _KIT_COLUMNS[key] = dict(columns)
    else:
        _KIT_COLUMNS.pop(key, None)


def noted_columns(path: str | Path) -> dict[str, Any]:
    """The note :func:`note_kit_columns` kept for a kit file (empty if none)."""
    return dict(_KIT_COLUMNS.get(Path(path).resolve(), {}))


def _file_entry(p: str | Path) -> dict[str, Any]:
    entry: dict[str, Any] = {"path": _rel(p), "sha256": sha256_file(p)}
    columns = noted_columns(p)
    if columns:
        entry["columns"] = columns
    return entry


def record(
    *,
    output: str | Path,
    rule: str,
    function: str,
    inputs: Mapping[str, str | Path | Sequence[str | Path]],
    params: Mapping[str, Any] | None = None,
    events: Sequence[Event] = (),
    sources: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Build the provenance record of one derived file.

    Parameters
    ----------
    output : path
        The derived file the record describes.
    rule : str
        The Snakemake rule (or command) that made it.
    function : str
        Dotted name of the method (``"pipeline.derive.engine_map.build.grid_fuel_map"``).
    inputs : mapping
        Named raw or derived inputs, each a path or list of paths; each is
        hashed.
    params : mapping, optional
        The parameters the method used.
    events : sequence of Event
        Every point dropped, added, extrapolated or estimated, with the reason.
    sources : mapping, optional
        Where scalar inputs came from (the ``source`` strings of
        ``vehicle.yaml``).
    """
    files = {}
    for name, value in inputs.items():
        paths = [value] if isinstance(value, (str, Path)) else list(value)
        files[name] = [_file_entry(p) for p in paths]
    return {
        "output": _rel(output),
        "rule": rule,
        "function": function,
        "inputs": files,
        "params": dict(params or {}),
        "sources": dict(sources or {}),
        "events": [e.to_dict() for e in events],
        "code": code_version(),
        "packages": package_versions(),
    }


def write_provenance(output: str | Path, **kwargs: Any) -> Path:
    """Write the provenance record beside ``output``; see :func:`record`."""
    prov = provenance_path(output)
    write_json(prov, record(output=output, **kwargs))
    return prov
