# A cluster-scale sweep of the section-4 bridge: dynamic amplification over speed,
# acceleration, road class, bridge damping and roughness realisations (8052 cases: the smooth
# road once, 15 realisations of each rough class).
# Run:   snakemake --configfile config/sweep.yaml --profile profiles/default   (or profiles/slurm)
# Result: results/sweep.nc (the varied keys as dimensions, one peak value per case) and
#         results/sweep_peaks.csv (one row per case).
cases_dir: config/cases
results_dir: results
batch_size: 4026               # cases per job: 8052 cases -> 2 jobs, one on each of 2 cores (one job start-up each: imports and the first calls of the compiled kernels; a job's memory does not grow with its cases)

roughness:
  start: -40.0                 # [m]
  length: 100.0                # [m] covers x_front/L up to 1.5 on the 25 m deck plus the wheelbase
  tracks: 2
  track_spacing: 1.8           # [m]
  waviness: 2.0
  # band [cycles/m]: the case schema's road.band, assumed
  coherence: 4.0
  dx: 0.01                     # [m]

studies:
  sweep:
    base: section4-bridge.yaml
    # the automatic step (1 ms here; the case file gives the paper's 5 ms, at which the deck
    # acceleration at 120 km/h on the roughest roads is more than 15 % off: tests/test_config.py)
    set: {solver.time_step: null}
    keep_histories: false      # peaks only: 8052 histories would be ~1 GB
    vary:                      # road first: the cases of a batch then share one profile
      road.class: [smooth, A, B, C, D]
      road.seed: {first: 1, count: 15}                               # the smooth road: the first only
      motion.speed: {start: 11.1111111, stop: 33.3333333, num: 11}   # 40 to 120 km/h [m/s]
      motion.acceleration: [-1.5, 0.0, 1.5, 3.0]                     # [m/s^2]; -3 would stop before 1.5 L at 40 km/h
      bridge.damping_ratio: [0.0, 0.025, 0.05]
    figures: [sweep_speed, sweep_acceleration, sweep_damping]
    tables: [code_comparison]      # where the amplification exceeds AASHTO LRFD and JTG D60
