"""What kit validation found, remembered between Snakemake invocations.

Snakemake builds its DAG on every invocation, and every kit is validated
before any job runs (``workflow/rules/common.smk``). Reading a large kit
(a 200 MB accessory log) on each ``snakemake -n`` would take seconds, so a
kit that passed is remembered in ``.snakemake/kit_check/<vehicle>.json``
(Snakemake's own folder: never committed, never a user file).

The record is keyed by

* the validators' code: SHA-256 over every ``pipeline/**/*.py`` (the readers,
  the contract, the units and whatever they import), so an edit to a check
  re-validates every kit;
* every file in the kit's folders (``raw/<lab>/<vehicle>/``, the only place a
  kit may read): its SHA-256, and beside it the file's ``(size, mtime_ns,
  ctime_ns, inode)``.

A file whose ``(size, mtime_ns, ctime_ns, inode)`` is unchanged is taken as
unchanged without reading it; any difference (an edit, a copy, a ``touch``)
makes the file be hashed, and only a different SHA-256 counts as a change.
``ctime`` cannot be set back by a program (``touch -d`` sets only ``mtime``),
so an edit that restores ``mtime`` still shows. Only a kit that passed is
remembered: a kit with problems is validated again each time, so its
problems are always listed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from pipeline.errors import KitError
from pipeline.kit.schema import Kit
from pipeline.provenance import atomic_path, sha256_file

#: bump when the record's layout changes
FORMAT = 1
_CODE_DIR = Path(__file__).resolve().parents[1]


def validator_code_sha256() -> str:
    """SHA-256 over the source of every ``pipeline/**/*.py`` (paths and bytes, sorted by path)."""
    h = hashlib.sha256()
    for p in sorted(_CODE_DIR.rglob("*.py")):
        if "__pycache__" in p.parts:
            continue
        h.update(p.relative_to(_CODE_DIR).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def _stat_key(st: os.stat_result) -> list[int]:
    return [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]


def kit_file_stats(kit: Kit) -> dict[str, list[int]]:
    """Every file in the kit's folders (symlinks followed) -> ``[size, mtime_ns, ctime_ns, inode]``."""
    out = {}
    for d in kit.kit_dirs():
        for p in sorted(d.rglob("*")):
            if p.is_file():
                out[p.as_posix()] = _stat_key(p.stat())
    return out


def cache_path(vehicle: str, cache_dir: str | Path = ".snakemake/kit_check") -> Path:
    return Path(cache_dir) / f"{vehicle}.json"


def _read(path: Path) -> dict | None:
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and rec.get("format") == FORMAT else None


def remembered_valid(kit: Kit, path: Path) -> bool:
    """Whether the record at ``path`` shows this kit, as it is now, passed with this code.

    Files whose stat key changed are hashed; when every hash still matches,
    the record is refreshed with the new stat keys (so the next call reads
    nothing) and the answer is yes.
    """
    rec = _read(path)
    if rec is None or rec.get("code_sha256") != validator_code_sha256() or rec.get("vehicle") != kit.vehicle:
        return False
    known = rec.get("files", {})
    now = kit_file_stats(kit)
    if set(now) != set(known):
        return False
    refreshed = False
    for name, key in now.items():
        if known[name]["stat"] == key:
            continue
        if sha256_file(name) != known[name]["sha256"]:
            return False
        known[name]["stat"] = key
        refreshed = True
    if refreshed:
        _write(path, rec)
    return True


def snapshot(kit: Kit) -> dict:
    """The record of the kit as it is now: every file's SHA-256 and stat key, and the code's hash."""
    files = {name: {"sha256": sha256_file(name), "stat": key} for name, key in kit_file_stats(kit).items()}
    return {"format": FORMAT, "vehicle": kit.vehicle, "code_sha256": validator_code_sha256(), "files": files}


def _write(path: Path, rec: dict) -> None:
    try:
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(rec, sort_keys=True, indent=1) + "\n", encoding="utf-8")
    except OSError:  # a read-only project still validates; it only cannot remember
        pass


def validate_remembered(kit: Kit, cache_dir: str | Path = ".snakemake/kit_check") -> tuple[list[KitError], bool]:
    """Validate a kit unless a record shows it passed as it is now.

    Returns
    -------
    problems : list of KitError
        Every problem (empty for a valid kit).
    remembered : bool
        Whether the answer came from the record (nothing validated).
    """
    path = cache_path(kit.vehicle, cache_dir)
    if remembered_valid(kit, path):
        return [], True
    from pipeline.kit.readers import validate  # here: importing pandas alone costs a no-op run 0.4 s

    before = snapshot(kit)  # taken first: a file edited while it is validated is not remembered as valid
    problems = validate(kit)
    unchanged = {name: f["stat"] for name, f in before["files"].items()} == kit_file_stats(kit)
    if not problems and unchanged:
        _write(path, before)
    return problems, False
