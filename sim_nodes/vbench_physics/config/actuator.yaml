# Servo actuator model (section 2.6.1: +/-100 mm, 0.1-200 Hz, >= 100 kN). Units in the keys.
# mode: servo = closed-loop position tracking as a 2nd-order low-pass of the given bandwidth;
#       ideal = perfect tracking of the setpoint (for analysis).
mode: servo
bandwidth_hz: 40.0
damping_ratio: 0.7
stroke_m: 0.100
force_limit_n: 100000.0
platen_mass_kg: 100.0
