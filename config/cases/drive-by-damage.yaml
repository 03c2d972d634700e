# Drive-by damage passes: the section-4 deck of Yu et al. (2018) (config/cases/section4-bridge.yaml)
# crossed by a quarter car equal to one front corner of the section-4 vehicle (preset yu2018_car,
# docs/assumed-values.md), on a class-A road with 5 % measurement noise. The study (config/config.yaml,
# drive_by_damage) varies the deck's damage and draws the speed, the road and the noise per pass.
bridge:
  span: 25.0                  # L [m]
  elastic_modulus: 2.87e9     # E [Pa]
  second_moment_of_area: 2.90 # I [m^4]
  mass_per_length: 2303.0     # [kg/m]
  area: 0.9212                # [m^2] assumed (docs/assumed-values.md)
  damping_ratio: 0.025        # section 4.2 [1]
  elements: 50                # [1]: 0.5 m elements; nodes are added at the damaged zone's ends
vehicle:
  model: quarter_car
  # yu2018_car's body mass on one front wheel: body_mass * rear_axle_distance / wheelbase / 2
  # = 5000 kg * 2.15 m / (1.20 m + 2.15 m) / 2 = 1604.48 kg (the static share of the front axle, halved)
  body_mass: 1604.48          # [kg]
  wheel_mass: 187.5           # [kg]: yu2018_car's wheel_mass (one wheel)
  suspension_stiffness: 2.0e5 # [N/m]: yu2018_car's, one corner
  suspension_damping: 1.5e4   # [N s/m]: yu2018_car's, one corner
  tyre_stiffness: 1.0e6       # [N/m]: yu2018_car's, one tyre
  tyre_damping: 1.5e3         # [N s/m]: yu2018_car's, one tyre
motion: {speed: 10.0, acceleration: 0.0, end_position: 1.0}   # [m/s] (drawn per pass), [m/s^2], x/L at the end
tyres: {longitudinal_forces: "off"}   # constant speed: the vertical interaction only
road: {profile: iso8608, class: A, seed: 1, approach_length: 20.0}   # [m] of rough road before the deck, so
                              # that the vehicle's vibration is developed when it enters (seed drawn per pass)
measurement: {noise: 0.05, seed: 1}   # noise std over each signal's RMS [1]; seed drawn per pass
solver: {time_step: 0.005}    # [s], the paper's
