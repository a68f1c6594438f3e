"""Provenance records: hashes, determinism, atomic writes."""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np
import pytest
import xarray as xr

from pipeline.provenance import Event, atomic_path, dumps, provenance_path, write_netcdf, write_provenance


def test_record_hashes_inputs_and_is_byte_stable(tmp_path):
    raw = tmp_path / "raw.csv"
    raw.write_text("a,b\n1,2\n")
    out = tmp_path / "out.json"
    out.write_text("{}")
    kw = dict(rule="r", function="pipeline.x.f", inputs={"raw": raw}, params={"k": 1.5},
              events=[Event("dropped", "raw.csv line 2", "test", {"x": np.float64(1.0)})])
    p = write_provenance(out, **kw)
    first = p.read_bytes()
    write_provenance(out, **kw)
    assert p.read_bytes() == first
    rec = json.loads(first)
    assert rec["inputs"]["raw"][0]["sha256"] == hashlib.sha256(b"a,b\n1,2\n").hexdigest()
    assert rec["events"][0] == {"action": "dropped", "what": "raw.csv line 2", "reason": "test", "data": {"x": 1.0}}
    assert p == provenance_path(out) and p.name == "out.json.prov.json"
    assert "timestamp" not in rec


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.txt"]


def test_netcdf_bytes_depend_only_on_content(tmp_path):
    ds = xr.Dataset({"a": (("x",), np.arange(3.0), {"units": "1", "long_name": "a"})}, coords={"x": [0.0, 1, 2]})
    write_netcdf(tmp_path / "a.nc", ds)
    write_netcdf(tmp_path / "b.nc", ds)
    assert (tmp_path / "a.nc").read_bytes() == (tmp_path / "b.nc").read_bytes()


def test_json_has_no_nan():
    assert dumps({"x": float("nan")}) == '{\n  "x": null\n}\n'


def test_paths_do_not_depend_on_where_the_project_sits(tmp_path, monkeypatch):
    """Inside the project: relative to it; elsewhere: absolute. A '../..' path relative to the project would
    change with the folder the clone sits in (a report built from a temp clone differed by it)."""
    from pipeline import provenance

    outside = tmp_path / "kit" / "engine_map.csv"
    outside.parent.mkdir()
    outside.write_text("a\n1\n")
    monkeypatch.chdir(provenance.ROOT)  # the file is neither in the project nor in the working folder
    out = tmp_path / "kit" / "o.json"
    out.write_text("{}")
    rec = provenance.record(output=out, rule="r", function="f",
                            inputs={"raw": outside, "code": provenance.ROOT / "pipeline" / "kit" / "schema.py"})
    assert rec["inputs"]["raw"][0]["path"] == outside.resolve().as_posix()
    assert rec["inputs"]["code"][0]["path"] == "pipeline/kit/schema.py"
    monkeypatch.chdir(tmp_path)
    assert provenance.record(output=out, rule="r", function="f", inputs={"raw": outside}
                             )["inputs"]["raw"][0]["path"] == "kit/engine_map.csv"


def test_package_versions_are_the_installed_ones_in_every_record(tmp_path):
    """The versions are read once per process; each record still gets its own copy of them."""
    import importlib.metadata

    from pipeline.provenance import package_versions

    out = tmp_path / "out.json"
    out.write_text("{}")
    first = package_versions()
    assert first["numpy"] == importlib.metadata.version("numpy") == np.__version__
    first["numpy"] = "edited by a caller"
    rec = json.loads(write_provenance(out, rule="r", function="pipeline.x.f", inputs={}, params={}).read_bytes())
    assert rec["packages"]["numpy"] == np.__version__
    assert package_versions() == {**first, "numpy": np.__version__}


def test_code_hash_covers_every_source_and_follows_an_edit(tmp_path, monkeypatch):
    """The record's ``code_sha256`` over a small tree, worked by hand with hashlib in the order of the
    files' paths; it is kept between records only while no file is added, removed or edited."""
    from pathlib import Path

    from pipeline import provenance as P

    files = {"pipeline/a.py": b"x = 1\n", "pipeline/sub/b.py": b"y = 2\n", "simulate/c.py": b"z = 3\n",
             "workflow/scripts/d.py": b"w = 4\n", "pipeline/__pycache__/a.cpython-311.py": b"not code\n",
             "pipeline/notes.txt": b"not python\n"}
    for rel, data in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_bytes(data)
    monkeypatch.setattr(P, "ROOT", tmp_path)
    monkeypatch.setattr(P, "_CODE_HASH", {})

    def by_hand():
        h = hashlib.sha256()
        for rel in ("pipeline/a.py", "pipeline/sub/b.py", "simulate/c.py", "workflow/scripts/d.py"):
            h.update(rel.encode())
            h.update((tmp_path / rel).read_bytes())
        return h.hexdigest()

    first = P.code_version()["code_sha256"]
    assert first == by_hand()
    reads = []
    real = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: reads.append(self.name) or real(self))
    assert P.code_version()["code_sha256"] == first and reads == []  # nothing changed: nothing read
    c = tmp_path / "simulate/c.py"
    before = c.stat()
    c.write_bytes(b"z = 4\n")  # the same size, another content, a second later (whatever the clock's grain)
    os.utime(c, ns=(before.st_atime_ns, before.st_mtime_ns + 1_000_000_000))
    edited = P.code_version()["code_sha256"]
    assert edited == by_hand() and edited != first
    (tmp_path / "workflow/scripts/e.py").write_bytes(b"")
    assert P.code_version()["code_sha256"] != edited  # a new file is hashed too (its path)
