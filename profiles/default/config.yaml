# Snakemake reads this profile automatically when run from the project folder.
cores: 2
rerun-triggers: [mtime, params, input, software-env, code]
printshellcmds: true
show-failed-logs: true
