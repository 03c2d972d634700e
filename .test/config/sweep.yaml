# A small sweep for CI and the SLURM test: 30 cases in 3 batches (the smooth road once), peaks only.
cases_dir: config/cases
results_dir: results
batch_size: 10
roughness: {start: -20.0, length: 70.0, tracks: 2, track_spacing: 1.8, dx: 0.02, band: [0.05, 4.0]}
studies:
  sweep:
    base: section4-bridge.yaml
    set: {bridge.elements: 10, solver.time_step: 0.01}
    keep_histories: false
    vary:
      road.class: [smooth, A]
      road.seed: {first: 1, count: 2}
      motion.speed: [15.0, 20.0, 25.0, 30.0, 35.0]
      motion.acceleration: [0.0, 1.5]
    figures: [sweep_speed, sweep_acceleration]
    tables: [code_comparison]
