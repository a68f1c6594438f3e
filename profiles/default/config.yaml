# Snakemake reads this profile automatically when run from the project folder.
cores: 2
# run: jobs (the derivations, pipeline.workflow.jobs.in_process) in Snakemake's own threads, not a
# Snakemake process each: their imports are paid once a build
force-use-threads: true
rerun-triggers: [mtime, params, input, software-env, code]
printshellcmds: true
show-failed-logs: true
# The console shows progress (each job as it finishes, N of M steps) and what failed (the
# script's own error line: file, column, row); each job's detail stays in its log under logs/.
# Every job's inputs, outputs and reasons:  snakemake -q host ...  (or -q reason)
quiet: [rules, host]
