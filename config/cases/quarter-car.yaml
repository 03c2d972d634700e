# A quarter car (body, suspension, wheel, tyre) on the section-4 bridge.
bridge: {span: 25.0, elastic_modulus: 2.87e9, second_moment_of_area: 2.90, mass_per_length: 2303.0, area: 0.9212}
vehicle:
  model: quarter_car
  body_mass: 4000.0            # [kg]
  wheel_mass: 400.0            # [kg]
  suspension_stiffness: 4.0e5  # [N/m]
  suspension_damping: 1.2e4    # [N s/m]
  tyre_stiffness: 1.6e6        # [N/m]
  tyre_damping: 2.0e3          # [N s/m]
motion: {speed: 25.0, end_position: 1.5}
solver: {time_step: 0.005}
