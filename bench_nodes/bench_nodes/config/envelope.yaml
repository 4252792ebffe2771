# Servo actuator envelope of the vbench bench. Units are in the keys.
# Paper section 2.6.1: stroke +/-100 mm, frequency response 0.1-200 Hz, dynamic force >= 100 kN.
# Velocity and acceleration limits are not given in the paper; these are typical of a 100 kN
# servo-hydraulic actuator.
stroke_m: 0.100
velocity_mps: 1.0
acceleration_mps2: 50.0
force_n: 100000.0
band_lo_hz: 0.1
band_hi_hz: 200.0
# Largest share of the road's variance allowed above band_hi_hz (below band_lo_hz: a warning).
max_out_of_band_fraction: 0.05
# Force estimate (linear quarter-car on the bench): Table 1 masses, the bench tyre of
# section 2.6.1 read as 6e5 N/m and 5700 N s/m, a nominal suspension near 1 Hz with 30 %
# damping, and the actuator's own moving mass (an assumption).
sprung_mass_kg: 2400.0
unsprung_mass_kg: 300.0
platen_mass_kg: 100.0
tyre_stiffness_n_per_m: 6.0e+5
tyre_damping_n_s_per_m: 5700.0
nominal_suspension_stiffness_n_per_m: 1.0e+5
nominal_suspension_damping_n_s_per_m: 9300.0
