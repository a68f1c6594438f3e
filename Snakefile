# The teardown-kit workflow: raw/<lab>/<vehicle>/ -> derived/<vehicle>/ -> reports/<vehicle>.html
#
#   snakemake reports/malibu.html       (the default profile, profiles/default, sets cores)
#   snakemake --config cycles_mirror=../shared/data/cycles ...   to read schedules from a mirror folder
#
# Rules are thin: each runs the main() of one script in workflow/scripts/, which calls the pipeline's
# methods: as a run: job in Snakemake's own process (in_process: the derivations, the simulate job, the
# report) or as a script: job in a process of its own (the compile, the studies; docs/architecture.md).

configfile: "config/config.yaml"


include: "workflow/rules/common.smk"


# one validation of the whole configuration, defaults filled in (pipeline/workflow/config.py);
# the rules pass its blocks to their scripts through params:
from pipeline.workflow.config import workflow_config  # noqa: E402

try:
    WORKFLOW_CONFIG = workflow_config(config)
except ValueError as _e:
    raise WorkflowError(str(_e)) from None


include: "workflow/rules/kit.smk"
include: "workflow/rules/cycles.smk"


for _area in ("engine", "driveline", "simulate", "uncertainty", "validation", "report", "study"):
    if Path(f"workflow/rules/{_area}.smk").is_file():

        include: f"workflow/rules/{_area}.smk"


rule all:
    input:
        expand("reports/{vehicle}.html", vehicle=VEHICLES),
