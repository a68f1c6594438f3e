"""The workflow's configuration: one validated model, the single home of every default.

``config/config.yaml`` (and ``snakemake --config key=value``) is read by
Snakemake and validated here once, in the ``Snakefile``; the rules pass the
validated blocks to their scripts through ``params:`` (plain dicts of the
fields each rule uses, so a change reruns what it should). A key left out of
``config.yaml`` takes the default written here; a key that is misspelt, or a
value of the wrong type or range, stops the workflow before any job runs.

Settings that belong to one car (its converter's back-drive constants, its
rolling-radius assumptions) live in the kit's ``vehicle.yaml``, not here
(``docs/kit.md``). Every field carries its unit in its name.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

PositiveFloat = Annotated[float, Field(gt=0)]
Fraction = Annotated[float, Field(ge=0, lt=1)]


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    def subset(self, *names: str) -> dict:
        """The named fields as a plain dict (what a rule passes through ``params:``)."""
        data = self.model_dump()
        missing = [n for n in names if n not in data]
        if missing:
            raise KeyError(f"{type(self).__name__} has no field(s) {missing}")
        return {n: data[n] for n in names}


class EngineConfig(_Block):
    """Engine inputs (``docs/engine.md``): the fuel-map grid and the spin-down fit."""

    speed_step_rpm: PositiveFloat = Field(50.0, description="Fuel-map grid resolution in speed [rpm].")
    torque_step_Nm: PositiveFloat = Field(5.0, description="Fuel-map grid resolution in torque [Nm].")
    idle_margin_frac: Fraction = Field(0.1, description="The grid starts this fraction below idle speed [-].")
    speed_margin_frac: Annotated[float, Field(ge=0)] = Field(
        0.05, description="The grid ends this fraction above the top mapped speed [-].")
    torque_margin_frac: Annotated[float, Field(ge=0)] = Field(
        0.05, description="The torque axis reaches this fraction of the torque span below the lowest motoring "
                          "and above the highest max torque [-].")
    fit_degree: Annotated[int, Field(ge=1)] = Field(
        2, description="Degree of the loose surface fit that estimates fuel at the grid's edges [-].")
    edge_points_per_side: Annotated[int, Field(ge=2)] = Field(
        12, description="Estimated fuel points per grid side, corners included [-].")
    n_neighbours: Annotated[int, Field(ge=3)] = Field(
        8, description="Points used to extrapolate fuel onto the new max-torque curve [-].")
    throttle_tolerance_pct: Annotated[float, Field(ge=0)] = Field(
        2.0, description="Full-load map points this far below the car's full-load throttle are derated [%].")
    idle_torque_Nm: float = Field(0.0, description="Brake torque of the kit's idle fuel point [Nm].")
    wot_merge_tol_rpm: Annotated[float, Field(ge=0)] = Field(
        25.0, description="Chassis-dyno full-pedal points closer than this in speed are merged [rpm].")
    gridding_method: str = Field(
        "willans_residual", description="How scattered fuel is gridded: a name of "
                                       "pipeline.derive.engine_map.gridding.GRIDDING_METHODS.")
    spindown_end_speed_rpm: PositiveFloat = Field(
        500.0, description="The spin-down inertia fit matches the trace down to this speed [rpm].")

    @field_validator("gridding_method")
    @classmethod
    def _known_method(cls, name: str) -> str:
        from pipeline.derive.engine_map.gridding import GRIDDING_METHODS

        if name not in GRIDDING_METHODS:
            raise ValueError(f"expected one of {sorted(GRIDDING_METHODS)}, found {name!r}")
        return name

    def grid_params(self) -> dict:
        """The fields of :class:`pipeline.derive.engine_map.build.GridSettings`, the settings
        :func:`~pipeline.derive.engine_map.build.build_engine_map` takes, as a plain dict (a rule's ``params:``)."""
        return self.subset("speed_step_rpm", "torque_step_Nm", "idle_margin_frac", "speed_margin_frac",
                           "torque_margin_frac", "fit_degree", "edge_points_per_side", "n_neighbours",
                           "throttle_tolerance_pct", "idle_torque_Nm", "wot_merge_tol_rpm", "gridding_method")


#: physical knobs that had a second home here: each now lives once, in the kit's ``simulation:`` block
#: (``simulate.params.SimulationParameters``), read by the simulator and by the road-load derivation alike
MOVED_TO_THE_KIT = {
    "oil_temp_C": "the kit's vehicle.yaml simulation.oil_temp_C (simulate.params.SimulationParameters, "
                  "default 93.0 C), which the road-load derivation and the transmission figures read too",
    "coast_mass_factor": "the kit's vehicle.yaml simulation.dynamic_mass_factor (simulate.params."
                         "SimulationParameters, default 1.015), the same factor for the coastdown and the simulator",
}


class DrivelineConfig(_Block):
    """Driveline and vehicle inputs (``docs/driveline.md``)."""

    rolling_radius_factor: Annotated[float, Field(gt=0, le=1)] = Field(
        0.98, description="Rolling / unloaded tire radius when the kit gives no radius [-].")
    line_pressure_breakpoints: Annotated[int, Field(ge=2)] = Field(
        10, description="Torque breakpoints of the per-gear line-pressure table [-].")
    tc_speed_ratio_step: Annotated[float, Field(gt=0, lt=1)] = Field(
        0.01, description="Speed-ratio step of the converter table [-].")
    tc_extrapolation_span: Annotated[float, Field(gt=0, le=1)] = Field(
        0.2, description="Lowest span of tested speed ratio used to extrapolate to stall [-].")
    tc_capacity_degree: Annotated[int, Field(ge=1)] = Field(
        1, description="Polynomial degree of the K-factor extrapolation to stall [-].")
    tc_torque_ratio_degree: Annotated[int, Field(ge=1)] = Field(
        1, description="Polynomial degree of the torque-ratio extrapolation to stall [-].")
    tc_min_torque_fraction: Fraction = Field(
        0.02, description="Stand points below this fraction of the highest input torque are dropped [-].")
    trans_speed_max_rpm: PositiveFloat = Field(7000.0, description="Top input speed of the gearbox tables [rpm].")
    trans_speed_step_rpm: PositiveFloat = Field(250.0, description="Input-speed step of the gearbox tables [rpm].")
    trans_torque_max_Nm: PositiveFloat | None = Field(
        None, description="Top input torque of the gearbox tables [Nm]; None: twice the highest tested input torque.")
    trans_torque_step_Nm: PositiveFloat = Field(10.0, description="Input-torque step of the gearbox tables [Nm].")
    trans_pressure_step_bar: PositiveFloat = Field(1.0, description="Line-pressure step of the spin-loss table [bar].")
    trans_efficiency_floor: Annotated[float, Field(gt=0, le=1)] = Field(
        0.5, description="Gear efficiencies are held at or above this floor where extrapolated [-].")
    trans_spin_speed_degree: Annotated[int, Field(ge=1)] = Field(
        2, description="Polynomial degree in speed of the spin-loss fit [-].")
    coast_engine_torque_Nm: float | None = Field(
        None, description="Engine torque during the coastdown [Nm]; None: the motoring torque from engine.nc.")

    @model_validator(mode="before")
    @classmethod
    def _moved_to_the_kit(cls, data):
        moved = [key for key in MOVED_TO_THE_KIT if isinstance(data, Mapping) and key in data]
        if moved:
            raise ValueError("; ".join(f"driveline.{key} is no workflow setting: it is {MOVED_TO_THE_KIT[key]}"
                                       for key in moved))
        return data

    def transmission_params(self) -> dict:
        """The workflow's arguments of :func:`pipeline.derive.transmission.transmission_tables`."""
        d = self.subset("trans_speed_max_rpm", "trans_speed_step_rpm", "trans_torque_max_Nm", "trans_torque_step_Nm",
                        "trans_pressure_step_bar", "trans_efficiency_floor", "trans_spin_speed_degree")
        return {k.removeprefix("trans_"): v for k, v in d.items()}

    def converter_params(self) -> dict:
        """The workflow's arguments of :func:`pipeline.derive.torque_converter.converter_table`."""
        d = self.subset("tc_speed_ratio_step", "tc_extrapolation_span", "tc_capacity_degree",
                        "tc_torque_ratio_degree", "tc_min_torque_fraction")
        return {"speed_ratio_step": d["tc_speed_ratio_step"], "fit_span": d["tc_extrapolation_span"],
                "capacity_degree": d["tc_capacity_degree"], "torque_ratio_degree": d["tc_torque_ratio_degree"],
                "min_torque_fraction": d["tc_min_torque_fraction"]}


class SimulateConfig(_Block):
    """Simulator workflow settings (model parameters are the kit's ``simulation:`` block)."""

    closure_tol_pct: PositiveFloat = Field(
        0.01, description="A run whose energy audit closes worse than this fails the job [%].")


class ReportConfig(_Block):
    """The validation report."""

    band_pct: PositiveFloat = Field(3.0, description="The +/- band the verdict counts phases within [%].")


class UncertaintyConfig(_Block):
    """Propagation of the raw data's scatter (``docs/uncertainty.md``, ``pipeline/uncertainty/resampling.py``)."""

    replicates: Annotated[int, Field(ge=2)] = Field(
        200, description="Replicates of the joint set (every input resampled): the 95 % interval [-].")
    replicates_per_input: Annotated[int, Field(ge=2)] = Field(
        50, description="Replicates of each one-at-a-time set (one input resampled): the variance shares [-].")
    seed: Annotated[int, Field(ge=0)] = Field(
        20150114, description="Seed of every draw; replicate r of input i draws from (seed, r, i) [-].")
    batch_size: Annotated[int, Field(ge=1)] = Field(
        25, description="Replicates per Snakemake job [-].")
    in_report: bool = Field(
        False, description="The report shows intervals and sensitivities (runs the uncertainty jobs first); "
                           "false keeps the report's cold build fast [-].")


class ValidationConfig(_Block):
    """The V&V 20 comparison per phase (``docs/validation.md``, ``pipeline/uncertainty/validation.py``)."""

    in_report: bool = Field(
        False, description="The report shows the V&V 20 table (runs the validation jobs, and with u_input the "
                           "uncertainty jobs, first); false keeps the report's cold build fast [-].")
    k: PositiveFloat = Field(
        2.0, description="Coverage factor of the verdict: |E| <= k u_val is within the comparison's "
                         "uncertainty (2: about 95 %, ASME V&V 20 sec. 7-5) [-].")
    u_input: bool = Field(
        True, description="u_input from reports/<v>/uncertainty.csv (the uncertainty jobs); false: 'not "
                          "computed' [-].")
    u_method: bool = Field(
        True, description="u_method from the parametric bootstrap of the derivation; false: 'not computed' [-].")
    method_replicates: Annotated[int, Field(ge=2)] = Field(
        40, description="Replicates of the parametric bootstrap of the engine map's derivation [-].")
    method_replicates_other: Annotated[int, Field(ge=2)] = Field(
        20, description="Replicates of the parametric bootstrap of each other derivation (converter, "
                        "transmission, line pressure, road load) [-].")
    method_batch_size: Annotated[int, Field(ge=1)] = Field(
        10, description="Method replicates per Snakemake job [-].")
    seed: Annotated[int, Field(ge=0)] = Field(
        20150115, description="Seed of the method replicates; replicate r draws from (seed, r, 1000) [-].")
    fine_factor: Annotated[int, Field(ge=2)] = Field(
        16, description="The numerical reference step is the kit's step over this [-].")
    repeatability_default_pct: PositiveFloat | None = Field(
        None, description="One test's repeatability for a single test no repeat of the same lab and phase "
                          "pools; None: not estimated [% of mpg].")
    repeatability_default_source: str = Field(
        "", description="Where repeatability_default_pct comes from (shown in validation.csv) [-].")


class WorkflowConfig(_Block):
    """Everything ``config/config.yaml`` may hold, with its defaults."""

    cycles_mirror: str | None = Field(
        None, description="Folder of EPA schedules (udds.csv, ...: time_s,speed_mph) used instead of "
                          "downloading; None downloads.")
    cycles_download_timeout_s: PositiveFloat = Field(60.0, description="Timeout of one schedule download [s].")
    vehicle_json_parts: list[str] | None = Field(
        None, description="Parts vehicle.json gathers; None: every part (workflow/rules/kit.smk).")
    engine: EngineConfig = EngineConfig()
    driveline: DrivelineConfig = DrivelineConfig()
    simulate: SimulateConfig = SimulateConfig()
    report: ReportConfig = ReportConfig()
    uncertainty: UncertaintyConfig = UncertaintyConfig()
    validation: ValidationConfig = ValidationConfig()


#: the defaults, for the pipeline's functions and tests
DEFAULTS = WorkflowConfig()


def workflow_config(config: dict, file: str = "config/config.yaml") -> WorkflowConfig:
    """Validate Snakemake's ``config`` dict.

    Raises
    ------
    ValueError
        Naming the file, the key, what was expected and what was found, for
        every problem at once.
    """
    try:
        return WorkflowConfig.model_validate(dict(config))
    except ValidationError as e:
        lines = [f"{file}: {'.'.join(str(x) for x in err['loc'])}: {err['msg']} (found {err.get('input')!r})"
                 for err in e.errors()]
        raise ValueError(f"{file} is not a valid workflow configuration ({len(lines)} problem(s)):\n"
                         + "\n".join(lines)) from None
