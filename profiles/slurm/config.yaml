# Run the workflow on a SLURM cluster through Snakemake's executor plugin:
#   pip install -e '.[cluster]'
#   snakemake --profile profiles/slurm reports/malibu.html        (or a sweep: studies/<name>/summary.html)
# Every rule is a short single-core job; sweep batches are the long ones (resources in their rule).
executor: slurm
jobs: 50
latency-wait: 60
retries: 1
rerun-triggers: [mtime, params, input, software-env, code]
printshellcmds: true
show-failed-logs: true
default-resources:
  slurm_partition: "standard"   # set to your cluster's partition
  runtime: 20                   # minutes
  mem_mb: 2000
  cpus_per_task: 1
