"""An untrusted kit is confined to its folders, and its YAML cannot blow up.

Kits come from other organisations. These cases are the ones issue 11 found:
a ``files:`` override or a cycle ``file:`` naming any path, a symlink out of
the kit, a 700-byte alias bomb, a vehicle name that walks out of ``raw/``, a
stray folder whose name breaks every target. Each must fail with a message
naming the file (and line), never echoing the content of a file that is not
the kit's. The base kit is ``tests/kitfixture.py``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from kitfixture import VEHICLE
from pipeline.errors import KitError
from pipeline.kit.schema import check_vehicle_name, invalid_vehicles, load_kit, vehicles
from pipeline.kit.readers import validate

#: a file outside every kit, with content no message may show
SECRET = "SECRET-LINE-OUTSIDE-THE-KIT,root:x:0:0\n1,2\n"


def epa(root: Path, name: str = "") -> Path:
    return root / "raw" / "epa" / VEHICLE / name


def fev(root: Path, name: str = "") -> Path:
    return root / "raw" / "fev" / VEHICLE / name


def append_yaml(root: Path, text: str) -> None:
    with epa(root, "vehicle.yaml").open("a", encoding="utf-8") as f:
        f.write(text)


def secret_file(tmp_path: Path) -> Path:
    p = tmp_path / "outside" / "passwd"
    p.parent.mkdir()
    p.write_text(SECRET)
    return p


def the_error(root: Path) -> str:
    try:
        found = validate(load_kit(VEHICLE, root))
    except KitError as e:
        return str(e)
    assert len(found) == 1, found
    return str(found[0])


def test_files_override_to_an_absolute_path_is_refused(tiny_kit, tmp_path):
    secret = secret_file(tmp_path)
    append_yaml(tiny_kit, f"files:\n  engine_map: {secret}\n")  # the fixture's yaml has 27 lines: 28, 29
    msg = the_error(tiny_kit)
    assert "vehicle.yaml, line 29, column 'files.engine_map'" in msg
    assert "expected a file inside the kit's own folders (raw/<lab>/tinycar/)" in msg
    assert "SECRET" not in msg and "root:x" not in msg


def test_files_override_walking_up_is_refused(tiny_kit, tmp_path):
    secret_file(tmp_path)
    append_yaml(tiny_kit, "files:\n  wot_dyno: ../../../../outside/passwd\n")
    msg = the_error(tiny_kit)
    assert "column 'files.wot_dyno'" in msg and "resolves outside the kit" in msg
    assert "SECRET" not in msg


def test_cycle_file_outside_the_kit_is_refused(tiny_kit, tmp_path):
    secret = secret_file(tmp_path)
    text = epa(tiny_kit, "vehicle.yaml").read_text()
    epa(tiny_kit, "vehicle.yaml").write_text(text.replace(
        "  hwfet: {phases_s: [0, 765]}", f"  hwfet: {{phases_s: [0, 765]}}\n  mine: {{phases_s: [0, 1], file: {secret}}}"))
    msg = the_error(tiny_kit)
    assert "vehicle.yaml, line 28, column 'cycles.mine.file'" in msg  # right after hwfet (line 27)
    assert "SECRET" not in msg


def test_symlink_out_of_the_kit_is_refused_and_not_read(tiny_kit, tmp_path):
    secret = secret_file(tmp_path)
    fev(tiny_kit, "engine_map.csv").unlink()
    fev(tiny_kit, "engine_map.csv").symlink_to(secret)
    msg = the_error(tiny_kit)
    assert "engine_map.csv: expected a file inside the kit's own folders" in msg
    assert f"a link to {secret.as_posix()}" in msg
    assert "SECRET" not in msg


def test_vehicle_yaml_linked_from_outside_is_refused(tiny_kit, tmp_path):
    secret = secret_file(tmp_path)
    epa(tiny_kit, "vehicle.yaml").unlink()
    epa(tiny_kit, "vehicle.yaml").symlink_to(secret)
    with pytest.raises(KitError, match="vehicle.yaml: expected a file inside the kit's own folders") as e:
        load_kit(VEHICLE, tiny_kit)
    assert "SECRET" not in str(e.value)


def test_links_and_overrides_inside_the_kit_are_accepted(tiny_kit):
    """Lab folders are not special: a file in another lab's folder of the same vehicle, or a link within the kit."""
    other = tiny_kit / "raw" / "lab2" / VEHICLE
    other.mkdir(parents=True)
    fev(tiny_kit, "engine_map.csv").rename(other / "map.csv")
    append_yaml(tiny_kit, "files:\n  engine_map: ../../lab2/tinycar/map.csv\n")
    (fev(tiny_kit, "orig")).mkdir()
    epa(tiny_kit, "wot_dyno.csv").rename(fev(tiny_kit, "orig") / "wot_dyno.csv")
    epa(tiny_kit, "wot_dyno.csv").symlink_to(fev(tiny_kit, "orig") / "wot_dyno.csv")
    assert validate(load_kit(VEHICLE, tiny_kit)) == []


def alias_bomb() -> str:
    """Nine levels, each ten aliases of the one before: 10^9 strings if expanded (about 700 bytes)."""
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    prev = "a"
    for name in "bcdefghi":
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 10) + "]")
        prev = name
    return "\n".join(lines) + "\n"


def test_alias_bomb_fails_fast(tiny_kit):
    bomb = alias_bomb()
    assert 300 < len(bomb) < 800
    epa(tiny_kit, "vehicle.yaml").write_text(bomb)
    t0 = time.perf_counter()
    with pytest.raises(KitError) as e:
        load_kit(VEHICLE, tiny_kit)
    assert time.perf_counter() - t0 < 1.0
    assert "vehicle.yaml, line 2: expected valid YAML; found 'no YAML aliases (found *a): write the value out'" in str(e.value)


def test_alias_in_provenance_yaml_is_refused(tiny_kit):
    epa(tiny_kit, "provenance.yaml").write_text("files:\n  engine_map.csv: &m {status: measured}\n  wot_dyno.csv: *m\n")
    assert "provenance.yaml, line 3: expected valid YAML; found 'no YAML aliases (found *m)" in the_error(tiny_kit)


def test_deeply_nested_yaml_is_an_error_not_a_crash(tiny_kit):
    epa(tiny_kit, "vehicle.yaml").write_text("a: " + "[" * 50000 + "]" * 50000 + "\n")  # 100 kB
    with pytest.raises(KitError, match=r"vehicle.yaml: expected YAML nested a few levels deep"):
        load_kit(VEHICLE, tiny_kit)


def test_oversized_yaml_is_refused_without_parsing(tiny_kit):
    epa(tiny_kit, "vehicle.yaml").write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(KitError, match=r"vehicle.yaml: expected a YAML file of at most 1048576 bytes"):
        load_kit(VEHICLE, tiny_kit)


@pytest.mark.parametrize("name", ["../../escape", "a(b", "a b", "with/slash", ".hidden", "", "x" * 65, "cycles"])
def test_invalid_vehicle_names_are_refused(name):
    with pytest.raises(KitError, match="vehicle name"):
        check_vehicle_name(name)


@pytest.mark.parametrize("name", ["malibu", "synth8", "Golf-7_GTI", "a"])
def test_valid_vehicle_names_pass(name):
    assert check_vehicle_name(name) == name


def test_load_kit_refuses_a_name_that_walks_out(tiny_kit):
    with pytest.raises(KitError, match="vehicle name '../epa/tinycar'"):
        load_kit("../epa/tinycar", tiny_kit)


def test_stray_folder_is_ignored_by_discovery(tiny_kit):
    (tiny_kit / "raw" / "epa" / "a(b").mkdir()
    (tiny_kit / "raw" / "epa" / "a(b" / "vehicle.yaml").write_text("name: x\n")
    assert vehicles(tiny_kit) == [VEHICLE]
    assert invalid_vehicles(tiny_kit) == ["a(b"]


def test_validation_is_remembered_and_a_single_byte_change_is_caught(tiny_kit):
    """The record is keyed by content: a same-size edit with its mtime put back is still seen (ctime moves)."""
    from pipeline.kit.check_cache import validate_remembered

    cache = tiny_kit / ".snakemake" / "kit_check"
    kit = load_kit(VEHICLE, tiny_kit)
    assert validate_remembered(kit, cache) == ([], False)  # validated, then remembered
    assert validate_remembered(kit, cache) == ([], True)  # nothing read
    p = fev(tiny_kit, "trans_spin_loss.csv")
    st = p.stat()
    data = p.read_bytes()
    i = data.index(b"\n1,") + 1  # first data row's gear: 1 -> 7, a gear the 4-speed lacks; same size
    p.write_bytes(data[:i] + b"7" + data[i + 1:])
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns))  # the mtime put back, as a copy tool might
    problems, remembered = validate_remembered(kit, cache)
    assert not remembered
    assert [str(e) for e in problems] and "trans_spin_loss.csv, line 2, column 'gear'" in str(problems[0])


def test_a_touched_but_unchanged_file_is_still_remembered(tiny_kit):
    from pipeline.kit.check_cache import validate_remembered

    cache = tiny_kit / ".snakemake" / "kit_check"
    kit = load_kit(VEHICLE, tiny_kit)
    validate_remembered(kit, cache)
    os.utime(fev(tiny_kit, "engine_map.csv"))  # new mtime, same bytes: hashed, found equal
    assert validate_remembered(kit, cache) == ([], True)


def test_an_edit_of_the_validators_revalidates(tiny_kit, monkeypatch):
    from pipeline.kit import check_cache

    cache = tiny_kit / ".snakemake" / "kit_check"
    kit = load_kit(VEHICLE, tiny_kit)
    check_cache.validate_remembered(kit, cache)
    monkeypatch.setattr(check_cache, "validator_code_sha256", lambda: "0" * 64)
    assert check_cache.validate_remembered(kit, cache) == ([], False)


def test_an_invalid_kit_is_never_remembered(tiny_kit):
    from pipeline.kit.check_cache import cache_path, validate_remembered

    cache = tiny_kit / ".snakemake" / "kit_check"
    (fev(tiny_kit, "engine_map.csv")).write_text("speed_rpm\n")
    kit = load_kit(VEHICLE, tiny_kit)
    assert validate_remembered(kit, cache)[0]
    assert not cache_path(VEHICLE, cache).exists()
    assert validate_remembered(kit, cache)[0]  # listed again
