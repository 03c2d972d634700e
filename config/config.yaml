# The paper's reproduction: every figure family of Yu et al. (2018), as studies.
# A study = a base case (config/cases/) + fixed overrides (set) + a grid of varied keys (vary).
# Grid values: a list, {start, stop, num} (inclusive, evenly spaced) or {first, count} (integers).
# Varied keys become dimensions of results/<study>.nc (motion.speed -> entry_speed,
# road.class -> road_class, road.seed -> realisation, otherwise the last key component).
# figures: names of the figures drawn from the study (vbi.figures.FIGURES); tables: of vbi.figures.TABLES.
# sample: passes with case keys drawn per pass (vbi.study.sample_values): count passes of each grid
# point, the study's one dimension `pass`, the varied and drawn values coordinates along it.
# Units are SI (speeds in m/s: 40, 80, 120 km/h = 11.111, 22.222, 33.333 m/s).

cases_dir: config/cases        # base case files
results_dir: results           # everything the workflow writes
# batch_size: cases per simulate job, the schema's default (workflow/schemas/config.schema.yaml)

# Shared roughness realisations: one NetCDF profile per (class, seed), generated once.
roughness:
  start: -40.0                 # first position [m]: covers an approach and the wheelbase
  length: 120.0                # [m]: covers x_front/L up to 2 on the 30 m bridge and the 25 m deck
  tracks: 2                    # wheel tracks (the 7-DOF car rides two)
  track_spacing: 1.8           # [m] paper section 4: wheel paths 1.8 m apart
  waviness: 2.0                # ISO 8608 w [1] (paper eq. 12)
  # band: the cut-offs n1, n2 [cycles/m] of the case schema's road.band, assumed (the paper gives none)
  coherence: 4.0               # rho_r of exp(-rho_r d n) [1] (paper section 2.4)
  dx: 0.01                     # sample spacing [m]

studies:
  yang_wu_constant:            # Figs. 3-4: Yang & Wu rigid beam, 27.78 m/s, vertical only
    base: yang-wu-constant-speed.yaml
    figures: [fig03, fig04]
  yang_wu_braking:             # Figs. 5-7: braking from 50 m/s at -10 m/s^2, mu N at every wheel
    base: yang-wu-braking.yaml # mu = 0.3, h = 2.0 m assumed (docs/assumed-values.md)
    vary:
      vehicle.pitch_coupling: [true, false]   # paper "case 1" (with pitch coupling), "case 2" (Yang & Wu)
    figures: [fig05, fig06, fig07]
  speed:                       # Figs. 8-9 (section 4.1): constant 40, 80, 120 km/h, no damping, smooth
    base: section4-bridge.yaml
    set: {bridge.damping_ratio: 0.0}
    vary:
      motion.speed: [11.1111111, 22.2222222, 33.3333333]
    figures: [fig08, fig09]
  acceleration:                # Figs. 10-13 (section 4.2): 60 km/h at entry, damping 0.025, smooth
    base: section4-bridge.yaml
    set: {bridge.damping_ratio: 0.025}
    vary:
      motion.acceleration: [-3.0, -1.5, 0.0, 1.5, 3.0]
    figures: [fig10, fig11, fig12, fig13]
  roughness:                   # Figs. 14-16 (section 4.3): +2.5 m/s^2, no damping, classes A, B, C
    base: section4-bridge.yaml
    # one realisation, as the paper; 20 m of rough approach (assumed: the paper does not say)
    # so that the vehicle's vibration is developed when it enters
    set: {motion.acceleration: 2.5, bridge.damping_ratio: 0.0, road.seed: 1, road.approach_length: 20.0}
    vary:
      road.class: [A, B, C]
    figures: [fig14, fig15, fig16]
  damping:                     # Figs. 17-19 (section 4.3): +2.5 m/s^2, smooth, damping 0, 0.025, 0.05
    base: section4-bridge.yaml
    set: {motion.acceleration: 2.5}
    vary:
      bridge.damping_ratio: [0.0, 0.025, 0.05]
    figures: [fig17, fig18, fig19]
  roughness_spread:            # beyond the paper: 20 realisations per class
    base: section4-bridge.yaml
    set: {motion.acceleration: 2.5, bridge.damping_ratio: 0.0, road.approach_length: 20.0}
    vary:
      road.class: [A, B, C]
      road.seed: {first: 101, count: 20}
    figures: [spread_midspan, spread_body, spread_amplification]
  contact_models:              # beyond the paper: the class-C spread with the paper's linear tyre and
    base: section4-bridge.yaml # the unilateral one (the default), which lets a wheel hop
    set: {motion.acceleration: 2.5, bridge.damping_ratio: 0.0, road.approach_length: 20.0, road.class: C}
    vary:
      road.seed: {first: 101, count: 20}
      tyres.contact: [unilateral, linear]
    figures: [contact_models]
  # Beyond the paper: real bridges (README: Continuous decks). A three-span continuous deck
  # (20 + 25 + 20 m, section-4 properties, damping 0.025, config/cases/section4-continuous.yaml);
  # x_over_L and end_position are over the deck length (65 m).
  continuous_acceleration:     # the five accelerations of Figs. 10-13 from 60 km/h at entry
    base: section4-continuous.yaml
    # braking at -3 m/s^2 from 60 km/h stops after 46 m: end at x_front = 0.65 x 65 m = 42.25 m,
    # past the middle span's midspan (32.5 m)
    set: {motion.end_position: 0.65}
    vary:
      motion.acceleration: [-3.0, -1.5, 0.0, 1.5, 3.0]
    figures: [continuous_moment]
  continuous_speed:            # +2.5 m/s^2 from 40 to 120 km/h at entry: impact factors by response
    base: section4-continuous.yaml
    set: {motion.acceleration: 2.5}
    vary:
      motion.speed: {start: 11.1111111, stop: 33.3333333, num: 9}   # 40, 50, ..., 120 km/h
    figures: [continuous_amplification]
  damage:                      # the section-4 span healthy and with 30 % loss of E I over 1 m at 0.3 L
    base: section4-bridge.yaml
    set: {bridge.damage: [{start: 7.0, end: 8.0, stiffness_loss: 0.0}]}   # [m], [1]
    vary:
      bridge.damage.0.stiffness_loss: [0.0, 0.3]
    figures: [damage]
  # Beyond the paper: traffic (several vehicles on the deck, vbi.traffic) on the three-span deck:
  # the section-4 car at +2.5 m/s^2 from 60 km/h and a 5-axle tractor-semitrailer at constant
  # 90 km/h in the other lane (config/cases/traffic-continuous.yaml). The truck's start position
  # (its front axle at t = 0 [m], from the deck end it enters; negative: before it) decides where
  # the two front axles pass each other, which the figure computes from the x_front histories.
  traffic:                     # the truck coming the other way: car and truck meet
    base: traffic-continuous.yaml
    vary:
      vehicles.1.motion.start_position: {start: 50.0, stop: -70.0, num: 9}   # [m]: they meet across the deck
    figures: [traffic]         # draws traffic_following too
  traffic_following:           # the truck behind the car in the overtaking lane: it overtakes the car
    base: traffic-continuous.yaml
    set: {vehicles.1.motion.direction: forward}
    vary:
      # [m] behind the deck's start at t = 0; closer than 13.9 m, the truck (25 m/s) catches the car
      # (16.7 m/s + 2.5 m/s^2) before the car is the faster (values chosen so that it does so across the deck)
      vehicles.1.motion.start_position: [-1.0, -3.0, -5.0, -7.0, -9.0, -10.5, -11.75, -12.75, -13.5]
  # Beyond the paper: the design-code vehicles (AASHTO HL-93 truck, JTG D60 vehicle and EN 1991-2
  # LM1 tandem as moving forces) and a 5-axle tractor-semitrailer (vbi.presets, `vbi vehicles`) at
  # constant speed on a smooth road, against the codes' allowances (vbi.codes).
  code_vehicles:               # on the section-4 span (25 m, damping 0.025)
    base: code-vehicles-span.yaml
    vary:
      vehicle.preset: [aashto_hl93_truck, jtg_d60_vehicle, en1991_lm1_tandem, vbi2d_tractor_semitrailer]
      motion.speed: {start: 11.1111111, stop: 33.3333333, num: 9}   # 40, 50, ..., 120 km/h
    figures: [code_vehicles]   # draws code_vehicles_continuous too
  code_vehicles_continuous:    # on the three-span deck (20 + 25 + 20 m, damping 0.025)
    base: code-vehicles-continuous.yaml
    vary:
      vehicle.preset: [aashto_hl93_truck, jtg_d60_vehicle, en1991_lm1_tandem, vbi2d_tractor_semitrailer]
      motion.speed: {start: 11.1111111, stop: 33.3333333, num: 9}   # 40, 50, ..., 120 km/h
  # Beyond the paper: drive-by monitoring, what an instrumented vehicle measures (wheel and body
  # accelerations, the contact-point response back-calculated from them; vbi.simulation).
  drive_by_frequency:          # Yang, Lin & Yau (2004): the bridge's first frequency (2.08 Hz) read from a
    base: drive-by-frequency.yaml   # passing 1220 kg sprung mass (3.22 Hz), smooth road, no damping
    vary:
      motion.speed: [2.0, 5.0, 10.0]   # [m/s]
    figures: [drive_by_spectra]
    tables: [identified_frequency]
  drive_by_damage:             # a damage dataset: results/drive_by_damage.nc, 50 passes of each deck state
    base: drive-by-damage.yaml # the section-4 deck, a quarter car (one front corner of the section-4 car)
    keep_histories: false      # no per-case histories: the signals below instead
    batch_size: 250            # passes per simulate job: a pass takes ~20 ms, a job's start-up ~2 s
    signals:                   # what the vehicle measures on the deck, at fixed positions x / L
      variables: [measured_wheel_acceleration, measured_body_acceleration, measured_contact_point_response,
                  wheel_acceleration, body_acceleration, contact_point_response]   # noisy, then clean
      positions: 256           # [1]: x / L = (i + 1/2) / 256, 0.1 m apart (at 12 m/s a 5 ms step is 0.06 m)
    vary:
      bridge.damage:           # the deck's states: healthy, then a 1 m zone centred at 0.25, 0.5, 0.75 L
        - []                   # with 10, 20, 30 % of E I lost; start, end [m], stiffness_loss [1]
        - [{start: 5.75, end: 6.75, stiffness_loss: 0.1}]
        - [{start: 5.75, end: 6.75, stiffness_loss: 0.2}]
        - [{start: 5.75, end: 6.75, stiffness_loss: 0.3}]
        - [{start: 12.0, end: 13.0, stiffness_loss: 0.1}]
        - [{start: 12.0, end: 13.0, stiffness_loss: 0.2}]
        - [{start: 12.0, end: 13.0, stiffness_loss: 0.3}]
        - [{start: 18.25, end: 19.25, stiffness_loss: 0.1}]
        - [{start: 18.25, end: 19.25, stiffness_loss: 0.2}]
        - [{start: 18.25, end: 19.25, stiffness_loss: 0.3}]
    sample:                    # 50 passes of each state, each with its own draws (vbi.study.sample_values)
      count: 50
      seed: 12
      keys:
        motion.speed: {distribution: uniform, low: 8.0, high: 12.0}   # [m/s]
        road.seed: {distribution: sequence, first: 1001}              # a new class-A road each pass,
                                                                      # generated in its run (no file)
        measurement.seed: {distribution: sequence, first: 1}          # and new noise
    figures: [drive_by_damage]
