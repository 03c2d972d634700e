# A single sprung mass on the section-4 bridge (verification against modal superposition).
bridge: {span: 25.0, elastic_modulus: 2.87e9, second_moment_of_area: 2.90, mass_per_length: 2303.0, area: 0.9212}
vehicle: {model: sprung_mass, mass: 6000.0, stiffness: 6.0e5, damping: 1.0e4}   # kg, N/m, N s/m
motion: {speed: 20.0, end_position: 1.5}
tyres: {longitudinal_forces: "off"}
solver: {time_step: 0.005}
