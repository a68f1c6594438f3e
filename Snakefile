# The teardown-kit workflow: raw/<lab>/<vehicle>/ -> derived/<vehicle>/ -> reports/<vehicle>.html
#
#   snakemake reports/malibu.html       (the default profile, profiles/default, sets cores)
#   snakemake --config cycles_mirror=../shared/data/cycles ...   to read schedules from a mirror folder
#
# Rules are thin: each runs one script in workflow/scripts/ that calls the pipeline's methods.

configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/kit.smk"
include: "workflow/rules/cycles.smk"


for _area in ("engine", "driveline", "simulate", "report", "study"):
    if Path(f"workflow/rules/{_area}.smk").is_file():

        include: f"workflow/rules/{_area}.smk"


rule all:
    input:
        expand("reports/{vehicle}.html", vehicle=VEHICLES),
