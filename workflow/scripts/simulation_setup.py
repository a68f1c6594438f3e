"""Rule simulation_setup: derived/<vehicle>/simulation.json, the simulator's view of vehicle.yaml."""

from pipeline.kit.schema import load_kit
from pipeline.provenance import write_json, write_provenance
from pipeline.derive.simulation_setup import setup_sources, simulation_setup


def main(smk):
    kit = load_kit(smk.params.vehicle)
    write_json(smk.output.setup, simulation_setup(kit))
    write_provenance(smk.output.setup, rule="simulation_setup", function="pipeline.derive.simulation_setup.simulation_setup",
                     inputs={"vehicle_yaml": smk.input.vehicle_yaml}, params={}, sources=setup_sources(kit))
