# The paper's Table 9 comparison: air spring, original and optimised hydro-pneumatic units on
# the same class D road (one seed, shared by all three), 200 s each.
# Speed: the paper's is 40 km/h (section 2.2.2, Table 2). The bench cannot play class D at
# 40 km/h: the road's peak velocity (1.59 m/s for seed 1; white velocity spectrum, so no
# high-pass lowers it) exceeds the servo valve's 1.387 m/s no-load velocity (envelope.yaml).
# The actuator alone could play 32 km/h for seed 1 (33-35 km/h fail the valve's force-velocity
# limit). The specimens bind first. With issue 10's corrected strut (re-checked with
# `vbench simulate ... --csv`, wire_m and rod_m) the hydro-pneumatic units travel at most
# 60-64 mm at 32 km/h, but the air spring rides on its +/-100 mm end stops at every speed from
# 26 to 32 km/h (peak travel 110-111 mm, of the supervisor's 115 mm trip) and its tyre unloads
# more with speed: peak tyre extension 27.8 mm at 26 km/h, 31.6 at 28, 33.8 at 30, 38.9 at 32
# (supervisor: warn 30 mm, trip 40 mm). 26 km/h is the fastest speed at which every run
# completes without a tyre-unloading warning; pre-flight passes (stroke 82.5 mm, velocity
# 1.002 m/s, force 38.5 kN).
# High-pass 0.2 Hz: it keeps the stroke inside +/-100 mm (82.5 mm; 0.1 Hz gives 116 mm) and
# is sound for this bench: it removes wavelengths above 36 m at 26 km/h (below 0.028 cycles/m,
# in the lowest two ISO octaves), which a vehicle follows quasi-statically; its
# zero-phase gain is 0.9992 at the 1 Hz body mode and 0.9874 at 0.5 Hz, so the responses the
# comparison measures change by at most 0.11 dB at and above 0.5 Hz.
name: paper_table9
road_class: D
speed_kmh: 26.0
duration_s: 200.0
highpass_hz: 0.2
method: spectral
seed: 1
repeats: 1
pause_s: 2.0
suspensions: [air_spring, hp_original, hp_optimised]
