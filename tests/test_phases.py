"""Phases made of separate stretches (US06's city bag): declared in the kit, summed by the simulator."""

from __future__ import annotations

import numpy as np
import pytest

from kitfixture import VEHICLE
from pipeline.errors import KitError
from pipeline.kit.schema import load_kit


def _yaml(root):
    return root / "raw" / "epa" / VEHICLE / "vehicle.yaml"


def test_kit_accepts_a_phase_of_segment(tiny_kit):
    p = _yaml(tiny_kit)
    p.write_text(p.read_text().replace("hwfet: {phases_s: [0, 765]}",
                                       "hwfet: {phases_s: [0, 100, 600, 765], phase_of_segment: [1, 2, 1]}"))
    c = load_kit(VEHICLE, tiny_kit).config.cycles["hwfet"]
    assert c.segment_phases == (1, 2, 1) and c.n_phases == 2


@pytest.mark.parametrize("mapping, message", [
    ("[1, 2]", r"one phase per segment of phases_s \(3\), found 2"),
    ("[1, 3, 1]", r"numbering every phase 1\.\.3"),
])
def test_kit_rejects_a_bad_phase_of_segment(tiny_kit, mapping, message):
    p = _yaml(tiny_kit)
    p.write_text(p.read_text().replace("hwfet: {phases_s: [0, 765]}",
                                       f"hwfet: {{phases_s: [0, 100, 600, 765], phase_of_segment: {mapping}}}"))
    with pytest.raises(KitError, match=message):
        load_kit(VEHICLE, tiny_kit)


def test_simulator_sums_the_segments_of_a_phase(tmp_path, cycles_mirror):
    """Same run, cut 0-130 | 130-495 | 495-600: phase 1 = segments 1 + 3, phase 2 = segment 2 (sums)."""
    import simfixtures as fx
    from simulate.params import SimulationParameters
    from simulate import inputs
    from simulate.results import simulate_run

    p = SimulationParameters()
    d = inputs.load_derived(fx.write_derived(tmp_path), fx.SETUP, p)
    m = d.model(fx.SETUP, "heavy", p)
    sdt, sched = inputs.read_cycle(cycles_mirror / "us06.csv")
    seg = simulate_run(m, sdt, sched, (0, 130, 495, 600))
    bag = simulate_run(m, sdt, sched, (0, 130, 495, 600), segment_phases=(1, 2, 1))
    assert list(bag.acc.index) == [1, 2]
    np.testing.assert_allclose(bag.acc.loc[1].to_numpy(), (seg.acc.loc[1] + seg.acc.loc[3]).to_numpy())
    np.testing.assert_allclose(bag.acc.loc[2].to_numpy(), seg.acc.loc[2].to_numpy())
