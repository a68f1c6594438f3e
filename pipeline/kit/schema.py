"""The kit contract for ``vehicle.yaml``: pydantic v2 models and the kit loader.

A kit is everything measured on one vehicle (see ``docs/kit.md``). Its
``vehicle.yaml`` holds every scalar that is not a table. Each value may be
written bare (``650``) or with its source (``{value: 650, source: "..."}``);
here both become a :class:`Quantity` with ``.value`` and ``.source``, so the
audit trail can show where every number came from.

Models forbid unknown keys (``extra="forbid"``): a typo in a key is an error
that names the key and its line, never a silently ignored setting.
"""

from __future__ import annotations

import difflib
import functools
import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Generic, Literal, TypeVar

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from pipeline.errors import KitError
from pipeline.units import LB_TO_KG, LBF_TO_N, lbf_per_mph2_to_N_per_mps2, lbf_per_mph_to_N_per_mps

try:  # the simulator's parameters live beside the simulator's documentation
    from simulate.params import SimulationParameters
except ImportError:  # pragma: no cover - only while that module is being written
    SimulationParameters = None  # type: ignore[assignment]

T = TypeVar("T")

#: schedules the pipeline fetches from EPA; any other cycle needs its own file
STANDARD_CYCLES = ("udds", "hwfet", "us06", "la92")

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Fraction = Annotated[float, Field(gt=0, le=1)]
Percent = Annotated[float, Field(gt=0, le=100)]


class Quantity(BaseModel, Generic[T]):
    """A value with an optional source (``"brief: vehicle table"``, ``"assumed: why"``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    value: T
    source: str | None = None

    @model_validator(mode="before")
    @classmethod
    def _bare(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and "value" in data:
            return data
        return {"value": data}


class IdleFuel(Quantity[Positive]):
    """Idle fuel rate [g/s] with the fuel and instrument it was measured with.

    ``fuel`` names the entry of ``fuels`` the figure is expressed in
    (``vehicle`` or the map fuel); ``instrument`` says how it was measured: a
    ``fuel_meter`` figure is first put on the bag basis with the kit's
    meter/bag ratio.
    """

    fuel: str = "map"
    instrument: Literal["fuel_meter", "bag", "engine_dyno"] = "engine_dyno"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Engine(_Strict):
    displacement_L: Quantity[Positive]
    idle_speed_rpm: Quantity[Positive]
    idle_fuel_g_per_s: IdleFuel
    full_load_throttle_pct: Quantity[Percent]
    map_fuel: Quantity[str] = Quantity[str](value="map")


class TorqueConverter(_Strict):
    mass_kg: Quantity[Positive]
    diameter_m: Quantity[Positive]
    impeller_share: Quantity[Fraction] = Quantity[Fraction](value=2.0 / 3.0, source="default: BRIEF split 2/3 impeller")
    # converter constants the stand cannot give; the defaults are the ALPHA study's (SAE 2015-01-1140, docs/kit.md)
    inertia_k: Quantity[Positive] = Quantity[Positive](
        value=0.25, source="default: the study's J = k m r^2 converter estimate, k = 0.25")
    backdrive_torque_ratio: Quantity[Positive] = Quantity[Positive](
        value=0.98, source="default: the study's back-drive torque ratio")
    backdrive_k_gain: Quantity[Positive] = Quantity[Positive](
        value=1.7, source="default: the study's back-drive K, drive K mirrored about SR 1 and raised 70 %")
    coupling_k_multiple: Quantity[Positive] = Quantity[Positive](
        value=7.5, source="default: the study's K at SR 1, 7.5 x the highest drive K")


class Transmission(_Strict):
    gear_ratios: Quantity[Annotated[list[Positive], Field(min_length=1)]]
    final_drive_ratio: Quantity[Positive]

    @field_validator("gear_ratios")
    @classmethod
    def _decreasing(cls, q):
        r = q.value
        for i in range(1, len(r)):
            if r[i] >= r[i - 1]:
                raise ValueError(f"gear ratios strictly decreasing from 1st gear up (gear {i + 1}'s ratio below "
                                 f"gear {i}'s {r[i - 1]:g}), found {r[i]:g} for gear {i + 1} in {r}")
        return q

    @property
    def n_gears(self) -> int:
        return len(self.gear_ratios.value)


_TIRE = re.compile(r"^\s*(\d{3})\s*/\s*(\d{2,3})\s*Z?R\s*(\d{2})\s*$", re.IGNORECASE)


class Tire(_Strict):
    size: Quantity[str] | None = None
    rolling_radius_m: Quantity[Positive] | None = None

    @field_validator("size")
    @classmethod
    def _size(cls, q):
        if q is not None and not _TIRE.match(q.value):
            raise ValueError("a tire size like 215/60R16 (width/aspect R rim)")
        return q

    @model_validator(mode="after")
    def _one(self):
        if self.size is None and self.rolling_radius_m is None:
            raise ValueError("size or rolling_radius_m")
        return self

    def dimensions(self) -> tuple[float, float, float]:
        """Section width [mm], aspect ratio [%] and rim diameter [in] of ``size``."""
        m = _TIRE.match(self.size.value)
        return float(m.group(1)), float(m.group(2)), float(m.group(3))


class Fuel(_Strict):
    name: str
    density_kg_per_L: Quantity[Annotated[float, Field(gt=0.5, lt=1.2)]]
    lhv_MJ_per_kg: Quantity[Annotated[float, Field(gt=10, lt=130)]]
    carbon_weight_fraction: Quantity[Annotated[float, Field(ge=0, le=1)]]


class TestWeight(_Strict):
    """One chassis-dyno setting: inertia weight and target road load.

    Road load is given either in lbf, lbf/mph, lbf/mph² (``target_A_lbf`` ...)
    or in SI (``target_A_N``, ``target_B_N_per_mps``, ``target_C_N_per_mps2``).
    """

    __test__ = False  # not a pytest class

    etw_lb: Quantity[Positive]
    target_A_lbf: Quantity[NonNegative] | None = None
    target_B_lbf_per_mph: Quantity[float] | None = None
    target_C_lbf_per_mph2: Quantity[NonNegative] | None = None
    target_A_N: Quantity[NonNegative] | None = None
    target_B_N_per_mps: Quantity[float] | None = None
    target_C_N_per_mps2: Quantity[NonNegative] | None = None
    cycles: Quantity[Annotated[list[str], Field(min_length=1)]]

    @model_validator(mode="after")
    def _one_system(self):
        imperial = [self.target_A_lbf, self.target_B_lbf_per_mph, self.target_C_lbf_per_mph2]
        si = [self.target_A_N, self.target_B_N_per_mps, self.target_C_N_per_mps2]
        if all(q is not None for q in imperial) and all(q is None for q in si):
            return self
        if all(q is not None for q in si) and all(q is None for q in imperial):
            return self
        raise ValueError(
            "road load as all of target_A_lbf, target_B_lbf_per_mph, target_C_lbf_per_mph2 "
            "or all of target_A_N, target_B_N_per_mps, target_C_N_per_mps2 (one system, not both)"
        )

    @property
    def etw_kg(self) -> float:
        return self.etw_lb.value * LB_TO_KG

    def road_load_SI(self) -> tuple[float, float, float]:
        """Target road load ``(A [N], B [N/(m/s)], C [N/(m/s)²])``."""
        if self.target_A_N is not None:
            return (self.target_A_N.value, self.target_B_N_per_mps.value, self.target_C_N_per_mps2.value)
        return (
            self.target_A_lbf.value * LBF_TO_N,
            lbf_per_mph_to_N_per_mps(self.target_B_lbf_per_mph.value),
            lbf_per_mph2_to_N_per_mps2(self.target_C_lbf_per_mph2.value),
        )


class Accessories(_Strict):
    alternator_efficiency: Quantity[Fraction]
    mechanical_W: Quantity[NonNegative]
    electrical_load_from: Quantity[str]


class Cycle(_Strict):
    """Phase boundaries [s] of one cycle; ``file`` for a kit's own schedule.

    ``phases_s`` cuts the cycle into segments. By default segment *i* is
    phase *i*. A phase made of separate stretches (US06's city bag is its
    first 130 s and its last 105 s) is declared with ``phase_of_segment``:
    one phase number (1-based) per segment, e.g. ``phases_s: [0, 130, 495,
    600]`` with ``phase_of_segment: [1, 2, 1]``.
    """

    phases_s: Quantity[Annotated[list[NonNegative], Field(min_length=2)]]
    phase_of_segment: Quantity[list[Annotated[int, Field(ge=1)]]] | None = None
    file: str | None = None

    @model_validator(mode="after")
    def _segments(self):
        if self.phase_of_segment is not None:
            n_seg = len(self.phases_s.value) - 1
            ph = self.phase_of_segment.value
            if len(ph) != n_seg:
                raise ValueError(f"phase_of_segment with one phase per segment of phases_s ({n_seg}), found {len(ph)}")
            if sorted(set(ph)) != list(range(1, max(ph) + 1)):
                raise ValueError(f"phase_of_segment numbering every phase 1..{max(ph)} at least once, found {ph}")
        return self

    @property
    def segment_phases(self) -> tuple[int, ...]:
        """The phase (1-based) of each segment between ``phases_s`` boundaries."""
        if self.phase_of_segment is not None:
            return tuple(self.phase_of_segment.value)
        return tuple(range(1, len(self.phases_s.value)))

    @property
    def n_phases(self) -> int:
        return max(self.segment_phases)

    @field_validator("phases_s")
    @classmethod
    def _increasing(cls, q):
        p = q.value
        if p[0] != 0:
            raise ValueError(f"phase boundaries starting at 0 s, found {p[0]}")
        if any(b <= a for a, b in zip(p, p[1:])):
            raise ValueError(f"strictly increasing phase boundaries, found {p}")
        return q


class ColumnMap(_Strict):
    """A lab's own name, unit and coded values for one of our columns.

    ``name`` is the lab's header (with or without the unit inside it), sheet
    column or logger channel; without it the column keeps our name. ``unit``
    may be left out when the file states it (a units row, ``Name [unit]``, a
    channel's metadata); given in both places, they must agree. ``values``
    maps the lab's coded values to ours (``{P: 0, D1: 1}``, ``{hoch: up}``,
    ``{Volllast: full_load}``). ``fuel`` names the entry of ``fuels`` whose
    density converts a volume (flow) of fuel to mass; the default is the
    map fuel for the engine map and the vehicle fuel elsewhere.
    """

    name: str | None = None
    unit: str | None = None
    values: dict[str, str | int | float] | None = None
    fuel: str | None = None

    @field_validator("values", mode="before")
    @classmethod
    def _text_keys(cls, v):
        # YAML reads `1: up` with an int key; the file's cells are text
        return {str(k): val for k, val in v.items()} if isinstance(v, Mapping) else v


class Dialect(_Strict):
    """How a delimited text file is written, where the pipeline should not detect it
    (``pipeline.kit.labtext``); every key is optional and a stated one always wins."""

    encoding: str | None = None
    delimiter: Literal[",", ";", "\t", "tab", "|", "whitespace"] | None = None
    decimal: Literal[".", ","] | None = None
    thousands: Literal[".", ","] | None = None  # a separator of thousands groups (1.500,5): removed where it groups
    header_line: Annotated[int, Field(ge=1)] | None = None
    units_row: bool | None = None
    # rows under the header (and its units row) above the data that are neither: descriptions, a second
    # language's names; skipped, and their lines kept in the audit trail
    description_rows: Annotated[int, Field(ge=1, le=20)] | None = None


class FileSource(_Strict):
    """Where one kit file kind is, as the lab wrote it.

    ``path`` is a path, a glob (``elec/*.csv``) or a list of them, relative to
    the folder of ``vehicle.yaml``; the files are read in the order given (a
    glob's matches sorted by name) and joined. ``format`` is read from the
    extension unless stated. ``from_name`` takes columns from each file's
    name (``"{test_id}_{cycle}.csv"``), ``from_metadata`` from the preamble's
    ``key: value`` lines (``{cycle: Cycle}``), ``constants`` gives a column
    one value in every file. ``steady`` holds a stand log's steady-state
    criteria (``docs/kit.md``, continuous stand logs).
    """

    path: str | Annotated[list[str], Field(min_length=1)]
    format: Literal["text", "xlsx", "mdf"] | None = None
    dialect: Dialect = Dialect()
    sheet: str | None = None
    from_name: str | None = None
    from_metadata: dict[str, str] = {}
    constants: dict[str, str | int | float] = {}
    steady: Any = None  # pipeline.kit.steady_state.SteadyCriteria (validated below: that module imports pandas,
    # which the workflow does not load while it parses its rules)

    @field_validator("steady")
    @classmethod
    def _criteria(cls, v):
        if v is None:
            return v
        from pipeline.kit.steady_state import SteadyCriteria

        try:
            return v if isinstance(v, SteadyCriteria) else SteadyCriteria.model_validate(v)
        except ValidationError as e:
            err = e.errors()[0]
            where = ".".join(str(p) for p in err["loc"])
            raise ValueError(f"steady criteria of docs/kit.md ({where}: {err['msg']})") from None

    @field_validator("from_name")
    @classmethod
    def _pattern(cls, v):
        if v is not None and not re.search(r"\{[A-Za-z_][A-Za-z0-9_]*\}", v):
            raise ValueError("a file-name pattern with at least one {column} placeholder, e.g. '{test_id}.csv'")
        return v

    @property
    def patterns(self) -> list[str]:
        return [self.path] if isinstance(self.path, str) else list(self.path)

    @property
    def is_plain(self) -> bool:
        """One file in the kit's own dialect, as before any of these keys existed."""
        return (isinstance(self.path, str) and self.format is None and self.dialect == Dialect()
                and self.sheet is None and self.from_name is None and not self.from_metadata
                and not self.constants and self.steady is None and not any(c in self.path for c in "*?["))


class AcceptedBound(_Strict):
    """A plausibility bound the kit exceeds on purpose (a race engine, an odd gearbox)."""

    reason: Annotated[str, Field(min_length=1, pattern=r"\S")]


class Plausibility(_Strict):
    """``plausibility:``: bounds of ``docs/plausibility.md`` this kit accepts, each with its reason."""

    accept: dict[str, AcceptedBound] = {}

    @field_validator("accept")
    @classmethod
    def _known(cls, accept):
        from pipeline.kit.plausibility import BOUNDS

        for name in accept:
            if name not in BOUNDS:
                close = difflib.get_close_matches(name, list(BOUNDS), n=1)
                raise ValueError(f"a bound name of docs/plausibility.md"
                                 f"{f' (did you mean {close[0]!r}?)' if close else ''}, found {name!r}")
        return accept


def _simulation_type():
    return SimulationParameters if SimulationParameters is not None else dict


class VehicleConfig(_Strict):
    """The whole ``vehicle.yaml``."""

    name: str
    description: str = ""
    engine: Engine
    torque_converter: TorqueConverter
    transmission: Transmission
    tire: Tire
    fuels: dict[str, Fuel]
    test_weights: Annotated[dict[str, TestWeight], Field(min_length=1)]
    accessories: Accessories
    cycles: Annotated[dict[str, Cycle], Field(min_length=1)]
    files: dict[str, str | Annotated[list[str], Field(min_length=1)] | FileSource] = {}
    columns: dict[str, dict[str, ColumnMap]] = {}
    simulation: _simulation_type() = Field(default_factory=_simulation_type())  # type: ignore[valid-type]
    plausibility: Plausibility = Plausibility()

    @model_validator(mode="after")
    def _cross(self):
        if "vehicle" not in self.fuels:
            raise ValueError("fuels: an entry named 'vehicle' (the vehicle-test fuel)")
        if self.engine.map_fuel.value not in self.fuels:
            raise ValueError(f"engine.map_fuel naming an entry of fuels {sorted(self.fuels)}, "
                             f"found {self.engine.map_fuel.value!r}")
        if self.engine.idle_fuel_g_per_s.fuel not in self.fuels:
            raise ValueError(f"engine.idle_fuel_g_per_s.fuel naming an entry of fuels {sorted(self.fuels)}, "
                             f"found {self.engine.idle_fuel_g_per_s.fuel!r}")
        if self.accessories.electrical_load_from.value not in self.test_weights:
            raise ValueError(f"accessories.electrical_load_from naming a test weight {sorted(self.test_weights)}, "
                             f"found {self.accessories.electrical_load_from.value!r}")
        for name, tw in self.test_weights.items():
            for c in tw.cycles.value:
                if c not in self.cycles:
                    raise ValueError(f"test_weights.{name}.cycles: cycle {c!r} declared under cycles: "
                                     f"(with its phases_s), found only {sorted(self.cycles)}")
        for name, cyc in self.cycles.items():
            if cyc.file is None and name not in STANDARD_CYCLES:
                raise ValueError(f"cycles.{name}: a file (not one of the EPA schedules {list(STANDARD_CYCLES)})")
        return self


# ----------------------------------------------------------------------------
# YAML with line numbers, so an error names the line of the offending key


def _node_lines(node, path=()) -> dict[tuple, int]:
    """Map key paths of a composed YAML node tree to 1-based line numbers."""
    out = {path: node.start_mark.line + 1}
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            key = k.value
            out[path + (key,)] = k.start_mark.line + 1
            out.update({p: ln for p, ln in _node_lines(v, path + (key,)).items() if p != path + (key,)})
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            out.update(_node_lines(v, path + (i,)))
    return out


def _loc_line(lines: dict[tuple, int], loc: tuple) -> int | None:
    # pydantic locations include model-internal steps ("value", generic names);
    # take the longest prefix that exists in the YAML.
    parts = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p == "function-after")))
    for n in range(len(parts), 0, -1):
        if parts[:n] in lines:
            return lines[parts[:n]]
    return None


#: the largest YAML file of a kit that is read [bytes]; a vehicle.yaml is a few kB
MAX_YAML_BYTES = 1 << 20


class _KitYamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader without aliases: ``*name`` is refused where it appears.

    An alias lets a few hundred bytes expand into gigabytes (each level
    repeating the one before); a kit has no need for them.
    """

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, f"no YAML aliases (found *{event.anchor}): write the value out", event.start_mark)
        return super().compose_node(parent, index)


def decode_utf8(path: Path, data: bytes, csv: bool = False) -> str:
    """The text of a kit file, which must be UTF-8 (a byte-order mark is dropped).

    Parameters
    ----------
    path : Path
        The file, for the error.
    data : bytes
        Its content.
    csv : bool
        Name the CSV column (from the header) the offending byte is in.

    Raises
    ------
    KitError
        Naming the line (and column) and the byte that is not UTF-8, and the likely cause.
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        start = data.rfind(b"\n", 0, e.start) + 1
        line = data.count(b"\n", 0, e.start) + 1
        col = len(data[start:e.start].decode("utf-8", "replace")) + 1
        column = None
        if csv:
            header = data.split(b"\n", 1)[0].decode("utf-8", "replace").rstrip("\r").split(",")
            field = data[start:e.start].count(b",")
            column = header[field].strip() if field < len(header) else None
        raise KitError(path, "UTF-8 text (save the file as UTF-8; a byte like this is often a Latin-1 or "
                             f"Windows-1252 character such as a degree sign), at character {col} of the line",
                       column=column, line=line, found=f"byte 0x{data[e.start]:02x}") from None


def _finite_yaml_float(text: str) -> bool:
    """Whether a YAML float scalar (``.nan``, ``-.inf``, ``1e999``, ``1_000.5``) is a finite number."""
    v = text.replace("_", "").strip().lower()
    if v.endswith(("inf", "nan")):
        return False
    try:
        return math.isfinite(float(v))
    except ValueError:  # a YAML 1.1 sexagesimal float such as 1:30.5 is finite
        return True


def _yaml_checks(path: Path, node, keys=()) -> None:
    """Duplicate keys and non-finite numbers, which PyYAML lets through, as errors with their line."""
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for k, v in node.value:
            key = str(k.value)
            line = k.start_mark.line + 1
            if key in seen:
                raise KitError(path, f"each key once in its mapping (first given on line {seen[key]})",
                               column=".".join(map(str, keys + (key,))), line=line, found=f"{key} repeated")
            seen[key] = line
            _yaml_checks(path, v, keys + (key,))
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _yaml_checks(path, v, keys + (i,))
    elif isinstance(node, yaml.ScalarNode) and node.tag in ("tag:yaml.org,2002:float", "tag:yaml.org,2002:str"):
        # a float scalar, or text a number field would parse as one (NaN, inf): no kit value is either
        if (node.tag.endswith("float") and not _finite_yaml_float(node.value)) or (
                node.tag.endswith("str") and node.value.strip().lower().lstrip("+-") in ("nan", "inf", "infinity")):
            raise KitError(path, "a finite number (not NaN or infinity)", column=".".join(map(str, keys)) or None,
                           line=node.start_mark.line + 1, found=node.value)


def load_yaml(path: str | Path, what: str) -> tuple[Any, dict[tuple, int]]:
    """Read one YAML file of a kit safely: UTF-8, no aliases, no duplicate keys, finite numbers.

    Parameters
    ----------
    path : path
        The file.
    what : str
        What the file is, in words, for the error when it is missing.

    Returns
    -------
    data : object
        The parsed document (``None`` for an empty file).
    lines : dict
        Key path (tuple) -> 1-based line number.

    Raises
    ------
    KitError
        For a missing, oversized, non-UTF-8 or invalid file, naming the line.
    """
    path = Path(path)
    if not path.is_file():
        raise KitError(path, what, found="no such file")
    size = path.stat().st_size
    if size > MAX_YAML_BYTES:
        raise KitError(path, f"a YAML file of at most {MAX_YAML_BYTES} bytes", found=f"{size} bytes")
    text = decode_utf8(path, path.read_bytes())
    loader = _KitYamlLoader(text)
    try:
        node = loader.get_single_node()
        if node is not None:
            _yaml_checks(path, node)
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise KitError(path, "valid YAML", line=mark.line + 1 if mark else None, found=problem) from None
    except RecursionError:  # thousands of nested [ or {: the parser recurses once per level
        raise KitError(path, "YAML nested a few levels deep", found="nesting deeper than Python's recursion limit"
                       ) from None
    finally:
        loader.dispose()
    return data, (_node_lines(node) if node is not None else {})


def parse_vehicle_yaml(path: str | Path) -> VehicleConfig:
    """Read and validate a ``vehicle.yaml``.

    Raises
    ------
    KitError
        Naming the file, the key path (as ``column``), its line and what was
        expected, for the first problem found.
    """
    return _parse_vehicle_yaml(Path(path))[0]


def _parse_vehicle_yaml(path: Path) -> tuple[VehicleConfig, dict[tuple, int]]:
    data, lines = load_yaml(path, "the kit's vehicle.yaml (every scalar of the kit)")
    if not isinstance(data, dict):
        raise KitError(path, "a YAML mapping of the kit's scalars", found=type(data).__name__)
    try:
        return VehicleConfig.model_validate(data), lines
    except ValidationError as e:
        # a typo shows as an unknown key *and* a missing one: report the typo first
        errors = sorted(e.errors(), key=lambda err: err["type"] != "extra_forbidden")
        found = [_kit_error(path, lines, err) for err in errors]
        first = found[0]
        first.others = found[1:]
        raise first from None


def _kit_error(path: Path, lines: dict[tuple, int], err: Mapping[str, Any]) -> KitError:
    """One pydantic error as a KitError naming the key path and its line."""
    loc = tuple(err["loc"])
    parts = [str(p) for p in loc if not (isinstance(p, str) and "[" in p)]
    if err["type"] != "extra_forbidden":
        parts = [p for p in parts if p != "value"]  # the Quantity wrapper is an implementation detail
    key = ".".join(parts) or "(top level)"
    if err["type"] == "extra_forbidden":
        allowed = _allowed_keys(loc[:-1])
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        expected = "a known key"
        if close:
            expected += f" (did you mean '{close[0]}'?)"
        elif allowed:
            expected += f" (one of {', '.join(allowed)})"
        return KitError(path, expected, column=key, line=_loc_line(lines, loc), found=loc[-1])
    if err["type"] == "missing":
        return KitError(path, "this required key", column=key, line=_loc_line(lines, loc[:-1]), found="missing")
    found = err.get("input")
    if isinstance(found, (dict, list)) and len(repr(found)) > 80:
        found = None
    msg = err["msg"].removeprefix("Value error, ").removeprefix("Input should be ")
    if err.get("input", 0) is None:
        msg = "a value (it is empty)"
    return KitError(path, msg, column=key, line=_loc_line(lines, loc), found=found)


def _allowed_keys(parent: tuple) -> list[str]:
    model: Any = VehicleConfig
    for p in parent:
        if isinstance(p, int):
            continue
        field = getattr(model, "model_fields", {}).get(p)
        if field is None:
            # a dict entry (test weight name, fuel name...): the value type's fields
            continue
        ann = field.annotation
        args = getattr(ann, "__args__", ())
        candidates = [ann, *args]
        nxt = None
        for c in candidates:
            if isinstance(c, type) and issubclass(c, BaseModel):
                nxt = c
            for a in getattr(c, "__args__", ()):
                if isinstance(a, type) and issubclass(a, BaseModel):
                    nxt = a
        if nxt is None:
            return []
        model = nxt
    return sorted(getattr(model, "model_fields", {}))


# ----------------------------------------------------------------------------
# provenance.yaml: which files of the kit are measured (optional; the report shows it)

#: what a kit file can be; the report lists every file that is not ``measured``
PROVENANCE_STATUS = ("measured", "published", "reconstructed", "synthetic", "mixed", "estimated")


class _Open(BaseModel):
    """A provenance entry: the named keys are checked, free-text notes beside them are kept."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)


class ProvenanceFile(_Open):
    status: Literal[PROVENANCE_STATUS]  # type: ignore[valid-type]
    source: str | None = None
    notice: str | None = None
    generator: str | None = None


class ProvenanceParameter(_Open):
    name: str
    value: Any
    unit: str | None = None
    origin: str | None = None
    source: str | None = None
    reason: str | None = None


class KitProvenance(_Strict):
    """The whole ``provenance.yaml``: file status, reconstruction parameters, calibration."""

    files: dict[str, ProvenanceFile] = {}
    parameters: list[ProvenanceParameter] = []
    calibration: list[dict[str, Any]] = []


def parse_provenance_yaml(path: str | Path, file_names: set[str]) -> KitProvenance:
    """Read and validate a kit's ``provenance.yaml``.

    Parameters
    ----------
    path : path
        The file.
    file_names : set of str
        Names its ``files:`` may describe (the kit's files, relative to its folders).

    Raises
    ------
    KitError
        Naming the key path and its line, for the first problem.
    """
    path = Path(path)
    data, lines = load_yaml(path, "the kit's provenance.yaml")
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise KitError(path, "a YAML mapping with files:, parameters: and calibration:", found=type(data).__name__)
    for key, line in ((k, lines.get(("files", k))) for k in (data.get("files") or {})):
        if str(key) not in file_names:
            close = difflib.get_close_matches(str(key), sorted(file_names), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise KitError(path, f"a file of the kit{hint}", column=f"files.{key}", line=line, found=key)
    try:
        return KitProvenance.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        loc = tuple(err["loc"])
        key = ".".join(str(p) for p in loc) or "(top level)"
        if err["type"] == "extra_forbidden":
            error = KitError(path, "one of the keys files, parameters, calibration", column=key,
                             line=_loc_line(lines, loc), found=loc[-1])
        elif err["type"] == "missing":
            error = KitError(path, "this required key", column=key, line=_loc_line(lines, loc[:-1]), found="missing")
        else:
            found = err.get("input")
            msg = err["msg"].removeprefix("Value error, ").removeprefix("Input should be ")
            error = KitError(path, msg, column=key, line=_loc_line(lines, loc),
                             found=None if isinstance(found, (dict, list)) else found)
        raise error from None


# ----------------------------------------------------------------------------
# The kit on disk

# file kinds and where they live by default: the registry's (one record per kind, pipeline/kit/kinds.py)
from pipeline.kit.kinds import KIT_FILES, OPTIONAL_FILES  # noqa: E402,F401  (re-exported)


#: a kit's name, which is its ``<vehicle>`` folder and the Snakemake wildcard: letters, digits, ``_`` and
#: ``-``, starting with a letter or digit (no path separators, dots, spaces or brackets)
VEHICLE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")


#: folder names the project's own outputs use beside the kits' (derived/cycles/, reports/studies/)
RESERVED_NAMES = frozenset({"cycles", "studies"})


def check_vehicle_name(name: str) -> str:
    """Return ``name`` if it is a valid kit name (:data:`VEHICLE_NAME`); raise :class:`KitError` if not."""
    if str(name) in RESERVED_NAMES:
        raise KitError(f"vehicle name {str(name)!r}", f"a kit name other than {', '.join(sorted(RESERVED_NAMES))} "
                       "(the project's own output folders)", found=str(name))
    if not VEHICLE_NAME.fullmatch(str(name)):
        raise KitError(f"vehicle name {str(name)!r}",
                       f"a kit name of letters, digits, '_' and '-' (at most 64, matching {VEHICLE_NAME.pattern}); "
                       "it names the folders raw/<lab>/<vehicle>/ and every output", found=str(name))
    return str(name)


class Kit:
    """One vehicle's kit: its validated ``vehicle.yaml`` and where its files are.

    Parameters
    ----------
    vehicle : str
        The kit's name (the ``<vehicle>`` folder and Snakemake wildcard).
    root : path
        The project folder holding ``raw/``.
    """

    def __init__(self, vehicle: str, root: str | Path = "."):
        self.vehicle = check_vehicle_name(vehicle)
        self.root = Path(root)
        self.yaml_path = self.root / "raw" / "epa" / vehicle / "vehicle.yaml"
        if self.yaml_path.exists():
            self.confine(self.yaml_path)
        self.config, lines = _parse_vehicle_yaml(self.yaml_path)
        self._check_declared_paths(lines)
        unknown = sorted(set(self.config.files) - set(KIT_FILES) - {f"cycles/{c}" for c in self.config.cycles})
        if unknown:
            raise KitError(self.yaml_path, f"files: keys naming kit files ({', '.join(KIT_FILES)})",
                           column="files", found=unknown[0])
        unknown = sorted(set(self.config.columns) - set(KIT_FILES) - {"traces", "cycles"})
        if unknown:
            raise KitError(self.yaml_path, f"columns: keys naming kit files ({', '.join(k for k in KIT_FILES if k != 'vehicle')})",
                           column="columns", found=unknown[0])

    def kit_dirs(self) -> list[Path]:
        """The kit's folders, resolved: every ``raw/<lab>/<vehicle>/`` (lab names are free)."""
        return [d.resolve() for d in sorted((self.root / "raw").glob(f"*/{self.vehicle}")) if d.is_dir()]

    def confine(self, path: str | Path, *, column: str | None = None, line: int | None = None) -> Path:
        """Return ``path`` if it resolves (symlinks followed) inside one of :meth:`kit_dirs`.

        A kit comes from outside the project: it may name or link to any file,
        so every file the pipeline reads for it must lie inside its own folders.

        Raises
        ------
        KitError
            On ``vehicle.yaml`` (with ``column`` and ``line``) for a declared
            path, on the file itself for a symlink; the content of the file
            outside is never read.
        """
        path = Path(path)
        resolved = path.resolve()
        dirs = self.kit_dirs()
        if any(resolved.is_relative_to(d) for d in dirs):
            return path
        expected = (f"a file inside the kit's own folders (raw/<lab>/{self.vehicle}/); a kit may not read "
                    "files elsewhere")
        if column is not None:
            raise KitError(self.yaml_path, expected, column=column, line=line,
                           found=f"{path.as_posix()} (resolves outside the kit)")
        raise KitError(path, expected, found=f"a link to {resolved.as_posix()}" if path.is_symlink() or
                       resolved != path.absolute() else "a path outside the kit")

    def _check_declared_paths(self, lines: dict[tuple, int]) -> None:
        """Every ``files:`` and cycle ``file:`` entry of ``vehicle.yaml`` stays inside the kit."""
        for kind in self.config.files:
            line = lines.get(("files", kind))
            for pattern in self.source(kind).patterns:
                fixed = Path(re.split(r"[*?\[]", pattern, maxsplit=1)[0] or ".")
                self.confine(self.kit_dir / fixed, column=f"files.{kind}", line=line)
            for p in self.paths(kind, must_match=False):
                self.confine(p, column=f"files.{kind}", line=line)
        for name, c in self.config.cycles.items():
            if c.file is not None:
                self.confine(self.kit_dir / c.file, column=f"cycles.{name}.file",
                             line=lines.get(("cycles", name, "file")))

    @property
    def kit_dir(self) -> Path:
        """The folder of ``vehicle.yaml``; relative ``files:`` entries start here."""
        return self.yaml_path.parent

    def path(self, kind: str) -> Path:
        """Path of one kit file (``"engine_map"``, ``"vehicle"``, ...)."""
        if kind == "vehicle":
            return self.yaml_path
        if kind in self.config.files:
            found = self.paths(kind, must_match=False)
            return found[0] if found else self.kit_dir / self.source(kind).patterns[0]
        lab, name = KIT_FILES[kind]
        return self.root / "raw" / lab / self.vehicle / name

    def source(self, kind: str) -> FileSource:
        """How the kit's file(s) of one kind are written (a bare ``files:`` path or list, or a full entry)."""
        entry = self.config.files.get(kind)
        if entry is None:
            return FileSource(path=os.path.relpath(self.path(kind), self.kit_dir))
        if isinstance(entry, FileSource):
            return entry
        return FileSource(path=entry)

    def paths(self, kind: str, *, must_match: bool = True) -> list[Path]:
        """Every file of one kind, in the order read: each ``files:`` path or glob in turn (a glob's
        matches sorted by name); the default location when ``files:`` does not name the kind.

        Raises
        ------
        KitError
            On ``vehicle.yaml`` for a glob that matches no file (with ``must_match``).
        """
        if kind not in self.config.files:
            return [self.path(kind)]
        out: list[Path] = []
        for pattern in self.source(kind).patterns:
            if any(c in pattern for c in "*?["):
                matches = sorted(p for p in self.kit_dir.glob(pattern) if p.is_file())
                if ".." in Path(pattern).parts:  # pathlib's glob does not take ".." before a pattern part
                    base = Path(os.path.normpath(self.kit_dir / pattern))
                    matches = sorted(p for p in base.parent.glob(base.name) if p.is_file())
                if not matches and must_match:
                    raise KitError(self.yaml_path, f"files.{kind}: a pattern that matches at least one file",
                                   column=f"files.{kind}", found=f"{pattern} matches no file")
                out += matches
            else:
                out.append(self.kit_dir / pattern)
        # ``../../fev/<vehicle>/x.csv`` as raw/fev/<vehicle>/x.csv: the path a user finds (links are resolved
        # by :meth:`confine`, which every read goes through)
        return [Path(os.path.normpath(p)) for p in out]

    def cycle_file(self, cycle: str) -> Path | None:
        """The kit's own schedule file for ``cycle``, or ``None`` for an EPA schedule."""
        c = self.config.cycles[cycle]
        if c.file is None:
            return None
        return self.kit_dir / c.file

    def trace_files(self) -> dict[str, Path]:
        """Optional measured runs, ``traces/<test_id>.csv``, by test id."""
        d = self.kit_dir / "traces"
        return {p.stem: p for p in sorted(d.glob("*.csv"))} if d.is_dir() else {}

    @property
    def provenance_path(self) -> Path:
        """The kit's optional ``provenance.yaml`` (which files are measured), beside ``vehicle.yaml``."""
        return self.kit_dir / "provenance.yaml"

    def file_names(self) -> set[str]:
        """Names of the kit's files as ``provenance.yaml`` lists them (``engine_map.csv``, ``cycles/x.csv``)."""
        names = {self.path(kind).name for kind in KIT_FILES} | {"README.md"}
        for kind in self.config.files:
            for p in self.paths(kind, must_match=False):
                names |= {p.name, p.relative_to(self.kit_dir).as_posix() if p.is_relative_to(self.kit_dir) else p.name}
        names |= {f"cycles/{Path(c.file).name}" for c in self.config.cycles.values() if c.file is not None}
        names |= {f"traces/{p.name}" for p in self.trace_files().values()}
        return names

    def column_map(self, kind: str) -> dict[str, ColumnMap]:
        return dict(self.config.columns.get(kind, {}))

    def has(self, kind: str) -> bool:
        return any(p.is_file() for p in self.paths(kind, must_match=False))


@functools.lru_cache(maxsize=32)
def _cached(vehicle: str, root: str, mtime: float) -> Kit:
    return Kit(vehicle, root)


def load_kit(vehicle: str, root: str | Path = ".") -> Kit:
    """Load and validate a kit's ``vehicle.yaml``; see :class:`Kit`."""
    root = Path(root)
    yaml_path = root / "raw" / "epa" / check_vehicle_name(vehicle) / "vehicle.yaml"
    mtime = yaml_path.stat().st_mtime_ns if yaml_path.is_file() else -1
    return _cached(vehicle, str(root), mtime)


def vehicles(root: str | Path = ".") -> list[str]:
    """Names of the kits present: every ``raw/epa/<vehicle>/vehicle.yaml`` whose name is valid.

    See :func:`invalid_vehicles` for folders whose names are not kit names.
    """
    return sorted(p.parent.name for p in Path(root).glob("raw/epa/*/vehicle.yaml")
                  if VEHICLE_NAME.fullmatch(p.parent.name) and p.parent.name not in RESERVED_NAMES)


def invalid_vehicles(root: str | Path = ".") -> list[str]:
    """Folders ``raw/<lab>/<name>/`` whose names are not kit names (:data:`VEHICLE_NAME`); they are ignored."""
    return sorted({p.name for p in Path(root).glob("raw/*/*")
                   if p.is_dir() and (not VEHICLE_NAME.fullmatch(p.name) or p.name in RESERVED_NAMES)})
