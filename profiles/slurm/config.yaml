# Snakemake 9 profile: submit jobs to SLURM with snakemake-executor-plugin-slurm
# (tested with Snakemake 9.27.1 + plugin 2.8.0).
# Use:   SLURM_PARTITION=<partition> SLURM_ACCOUNT=<account> \
#          snakemake --profile profiles/slurm [--directory RUN_DIR] [targets...]
# Keys are Snakemake's long command-line options without the leading "--";
# a command-line option overrides the key here. NOTE: `--default-resources`
# on the command line replaces the WHOLE `default-resources` block below; to
# change one resource use `--set-resources RULE:NAME=VALUE` or the env vars.
#
# The two lines below switch on YTE templating so that `?expr` values are
# Python expressions; it is used only to read the partition/account from the
# environment (plain "$VAR" would stay a literal "$VAR" when the variable is unset).
__use_yte__: true
__definitions__:
  - import os

# Submit every non-local rule as a SLURM job (sbatch). Rules marked
# `localrule: True` still run in this Snakemake process.
executor: slurm

# At most this many SLURM jobs queued/running at once. Lower it if your
# cluster limits the number of jobs per user.
jobs: 100

# Resources every job gets unless its rule sets its own `resources:`.
default-resources:
  # Wall-time limit in minutes (sbatch -t). SLURM kills a job that runs longer
  # and Snakemake then fails it (state TIMEOUT). Raise it for long simulations.
  runtime: 60
  # Memory per job in MB (sbatch --mem). Use mem_mb, not mem_mb_per_cpu: a
  # default mem_mb_per_cpu would override every rule's own mem_mb.
  mem_mb: 2000
  # CPUs per job (sbatch --cpus-per-task). `threads` = the rule's `threads:`
  # (1 when unset). Do not write a fixed 1 here: it would override `threads:`.
  cpus_per_task: threads
  # Partition (sbatch -p), taken from $SLURM_PARTITION when set; when unset the
  # plugin uses the cluster's default partition (the one marked * in `sinfo`).
  ?if os.environ.get("SLURM_PARTITION"):
    slurm_partition: ?repr(os.environ["SLURM_PARTITION"])
  # Account (sbatch -A), taken from $SLURM_ACCOUNT when set; when unset the
  # plugin tries to guess it and otherwise submits without -A.
  ?if os.environ.get("SLURM_ACCOUNT"):
    slurm_account: ?repr(os.environ["SLURM_ACCOUNT"])

# How the plugin polls job states. `squeue --states=all` works without
# slurmdbd; the default `sacct` fails on clusters without accounting
# (AccountingStorageType=accounting_storage/none) and the run then hangs
# forever. squeue needs finished jobs to stay listed: SLURM's MinJobAge must be
# >= 3 x slurm-init-seconds-before-status-checks, otherwise the plugin switches
# to sacct by itself. Change to "sacct" on clusters with working accounting.
slurm-status-command: squeue

# Seconds before the first status poll of a new job, and the poll interval
# after a job finished. The interval grows by 10 s per poll without a finished
# job (up to 180 s). Keep it small for short jobs; at most MinJobAge / 3.
slurm-init-seconds-before-status-checks: 10

# Seconds to wait for a finished job's output files to become visible on the
# shared filesystem before declaring them missing. Raise on slow NFS/Lustre.
latency-wait: 30

# Print each rule's shell command (log readability, debugging).
printshellcmds: true

# Re-run jobs whose outputs an interrupted run left "incomplete".
rerun-incomplete: true

# Stop submitting new jobs after the first failure (jobs already queued or
# running are still waited for). Set to true to finish independent jobs.
keep-going: false

# Print the log of a failed job at the end of the run (SLURM logs of failed
# jobs are kept in .snakemake/slurm_logs/; those of successful jobs deleted).
show-failed-logs: true

# Number of times a failed job is resubmitted (0 = fail at once).
retries: 0

# Optional (uncomment): submit all jobs of a rule as one `sbatch --array`.
# slurm-array-jobs: all
