# EPA drive schedules: downloaded (or read from a mirror folder), checked, cached.
#
# The cached derived/cycles/<cycle>.csv is EPA's schedule whatever it was read from: obtain() checks it
# against EPA's published sample count and distance. So where it comes from (config cycles_mirror, or the
# download) is recorded in its provenance but is not a rerun trigger: neither an input nor a param. A run
# without the mirror (offline, or on another machine) keeps using a good cached schedule instead of
# refetching it. The script reads the mirror folder from the config for that reason (the one exception to
# "configuration through params").
#
# When the rule does rerun (its code changed, or the file is missing), its outputs are update(): Snakemake
# backs up the old files before the job and restores them if it fails, so a failed fetch (offline, EPA
# down) never destroys a good cache.


rule cycle:
    input:
        code=code("pipeline/kit/cycles.py", "workflow/scripts/cycle.py"),
    output:
        csv=update("derived/cycles/{cycle}.csv"),
        prov=update("derived/cycles/{cycle}.csv.prov.json"),
    params:
        timeout_s=lambda w: config.get("cycles_download_timeout_s", 60),
    wildcard_constraints:
        cycle="|".join(STANDARD_CYCLES),
    log:
        "logs/cycles/{cycle}.log",
    run:
        in_process("cycle", input, output, params, wildcards, log, rule, threads, config)
