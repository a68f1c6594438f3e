# EPA drive schedules: downloaded (or read from a mirror folder), checked, cached.


rule cycle:
    input:
        mirrored=lambda w: [f"{config['cycles_mirror']}/{w.cycle}.csv"] if config.get("cycles_mirror") else [],
        code=code("pipeline/cycles.py", "workflow/scripts/cycle.py"),
    output:
        csv="derived/cycles/{cycle}.csv",
        prov="derived/cycles/{cycle}.csv.prov.json",
    params:
        mirror=lambda w: config.get("cycles_mirror"),
        timeout_s=lambda w: config.get("cycles_download_timeout_s", 60),
    wildcard_constraints:
        cycle="|".join(STANDARD_CYCLES),
    log:
        "logs/cycles/{cycle}.log",
    script:
        "../scripts/cycle.py"
