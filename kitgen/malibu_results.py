"""The study's measured fuel economy at 4,000 lb ETW, as the BRIEF gives it.

``raw/epa/malibu/test_results.csv`` is this table, written by hand; a test
keeps the two equal. The generator uses it only to put the bag fuel of the
reconstructed fuel-meter file on a realistic scale.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
Using ALPHA (measured fuel economy table; via the project's BRIEF).
"""

#: (test_weight, cycle, phase) -> (mpg_min, mpg_avg, mpg_max), volumetric mpg from bag emissions
MEASURED_MPG: dict[tuple[str, str, int], tuple[float, float, float]] = {
    ("emissions", "udds", 1): (29.50, 29.87, 30.20),
    ("emissions", "udds", 2): (24.97, 26.01, 26.03),
    ("emissions", "hwfet", 1): (41.83, 42.03, 42.23),
    ("emissions", "us06", 1): (16.71, 16.84, 16.96),
    ("emissions", "us06", 2): (29.55, 29.96, 30.38),
    ("emissions", "la92", 1): (17.98, 18.40, 18.70),
    ("emissions", "la92", 2): (26.81, 26.84, 26.90),
}
