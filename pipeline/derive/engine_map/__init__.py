"""``engine.nc``: the gridded fuel map and the max-torque and motoring curves (``docs/engine.md``)."""
