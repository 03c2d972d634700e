# Snakemake 9 profile: local execution (no cluster).
# Use:   snakemake --profile profiles/default [--directory RUN_DIR] [targets...]
# Keys are Snakemake's long command-line options without the leading "--";
# anything given on the command line overrides the value here.

# Run jobs on this machine with as many parallel cores as it has.
# Change to a number (e.g. 4) to leave cores free for other work.
cores: all

# Print each rule's shell command before it runs (log readability, debugging).
printshellcmds: true

# Re-run jobs whose outputs were left "incomplete" by an interrupted or killed
# run, instead of stopping with an IncompleteFilesException.
rerun-incomplete: true

# Stop scheduling new jobs as soon as one job fails (Snakemake still waits for
# jobs that are already running). Set to true to finish all independent jobs.
keep-going: false

# Seconds to wait for a job's output files to appear after the job ends.
# Local filesystems need no delay; raise it only on slow network filesystems.
latency-wait: 5

# Print the log file(s) of a failed job at the end of the run.
show-failed-logs: true

# Number of times a failed job is retried before the run fails (0 = no retry).
retries: 0

# Progress display: Snakemake prints "N of M steps (P%) done" after every
# finished job as long as `quiet` is not set. Uncomment to hide parts of the
# output (choices: all, host, progress, reason, rules).
# quiet: [host]
