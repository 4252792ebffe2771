# Servo actuator envelope of the vbench bench. Units are in the keys.
# Paper section 2.6.1: stroke +/-100 mm, frequency response 0.1-200 Hz, dynamic force >= 100 kN.
stroke_m: 0.100
force_n: 100000.0
# Velocity and acceleration are not in the paper. They are derived here (and by
# vbench_core.envelope.derive_limits, tested against this hand calculation in
# tests/test_envelope_derived.py) from the rated force, the moving mass and the data of a typical
# 100 kN servo-hydraulic actuator:
# - supply pressure P_s = 21 MPa: the maximum of MTS Series 201 actuators ("high-pressure
#   (21 MPa [3000 psi] maximum) hydraulic fluid"; force = differential pressure x effective
#   piston area), MTS Series 201 Actuators Product Information, 100-145-483 C, p. 35.
# - servo valve: the largest an MTS Series 244/204 actuator's ports accommodate, 90 gpm
#   (esilab.com, "MTS Series 204 & 244 Actuator Specifications": "servo valves with flow ratings
#   up to 90 [gpm] for high piston rod velocity"), Q_R = 90 x 3.785411784 / 60 = 5.678 L/s,
#   rated, as servovalves are, at a 1000 psi = 6.895 MPa valve drop (Moog, "Electrohydraulic
#   valves... a technical look": "Servovalves are typically rated at 1,000 psi drop"; "the
#   pressure drop across the valve [should be] equal to one-third of the supply pressure").
# - piston area: the rated 100 kN is delivered with P_s / 3 across the valve, i.e. at a load
#   pressure of 2/3 P_s = 14 MPa: A = 100 kN / 14 MPa = 7.143e-3 m^2; stall force A P_s = 150 kN
#   (stall_load_n; optional key: without it there is no force-velocity check).
# - no-load velocity v_nl = Q_R sqrt(P_s / dP_R) / A = 5.678e-3 x sqrt(21 / 6.895) / 7.143e-3
#   = 1.387 m/s. Under load the valve allows (v / v_nl)^2 <= 1 - sign(v) F / F_stall (checked
#   per sample by pre-flight): the full 100 kN up to v_nl / sqrt(3) = 0.801 m/s.
# - acceleration: what the rod moves rigidly is the platen (piston, rod, load cell, platen,
#   platen_mass_kg below); the unsprung and sprung masses sit behind the tyre spring, and what
#   they cost at each frequency is the force check's (same quarter-car). With the static weight
#   W = (2400 + 300 + 100) kg x 9.80665 = 27.46 kN carried:
#   a = (100 kN - 27.46 kN) / 100 kg = 725.4 m/s^2. (The whole 2800 kg moved rigidly would allow
#   25.9 m/s^2, but it only moves rigidly far below the wheel-hop frequency, 7 Hz, where the
#   stroke already bounds acceleration: (2 pi f)^2 x 0.1 m = 3.9 m/s^2 at 1 Hz.)
# A smaller valve lowers v_nl in proportion; set velocity_mps to the valve fitted.
velocity_mps: 1.387
acceleration_mps2: 725.4
stall_load_n: 150000.0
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
