# Shipped as hp_vbench_nsga2: `vbench optimise suspension --pop 200 --generations 200 --seed 1`
# (issue 10's corrected strut: orifice law with entry/exit losses, hardware limits as
# constraints; class D at 40 km/h, ideal actuator; 50 535 evaluations, 30 min 13 s wall on a
# shared 2-core machine at load average 8-14), run at commit 4d58fba: before issue 11's pruning
# survival landed, so today's code with the same seed gives another front.
# On the study's road (`vbench simulate --suspension S --road D --speed-kmh 40 --duration-s 200
# --seed 1 --actuator ideal --json`), against hp_original / hp_optimised (Table 7):
#   RMS acceleration 1.281 m/s^2 (x0.566 / x0.668), deflection 14.14 mm (x1.52 / x1.29),
#   tyre load 4318 N (x0.689 / x0.789); static 14.90 MPa, chambers 8.73-20.32 MPa (abs);
#   limits violated: none (rating margin -0.358, buckling -0.847, accumulator ratio -0.667).
# Hardware limits: the same keys and bases as hp_original.yaml.
# Hydro-pneumatic strut chosen by `vbench optimise suspension` (analysis.design.suspension_opt):
# cluster 1 of 3 (K-means on the normalised front, 'balanced' compromise), the member nearest its centre,
# rounded to Table 7's grid (V0 0.5 L, d2 and d1 5 mm, dz and dj 0.5 mm): of its 32 neighbouring grid corners, the best feasible by the same rule.
# Front point: V0_L 2.507, d2_mm 73.57, d1_mm 42.86, dz_mm 8.227, dj_mm 3.655
# On the optimisation roads, relative to hp_original: front point 0.783/1.083/0.822, rounded 0.565/1.423/0.689 (accel/deflection/tyre load);
# rounded design feasible: yes; peak deflection 54.5 mm.
# Problem suspension-badce2a5a717304b, improved, pop 200, 200 generations.
type: hydropneumatic
statics: load_levelled
piston_rod_diameter_m: 0.045  # d1_mm (optimised)
bore_diameter_m: 0.07  # d2_mm (optimised)
orifice_4_diameter_m: 0.0085  # dz_mm (optimised)
orifice_6_7_diameter_m: 0.004  # dj_mm (optimised)
orifice_6_7_length_m: 0.02
orifice_minor_loss_coefficient: 1.5
precharge_pressure_pa: 12000000.0
precharge_volume_m3: 0.0025  # V0_L (optimised)
stroke_m: 0.6
polytropic_index: 1.4
discharge_coefficient: 0.82
oil_density_kg_per_m3: 870.0
oil_viscosity_pa_s: 0.04
levelling_time_constant_s: 0.0
rated_pressure_pa: 31500000.0
rod_pin_length_m: 1.15
rod_extension_m: 0.4
tube_allowable_stress_pa: 160000000.0
rod_youngs_modulus_pa: 210000000000.0
buckling_safety_factor: 3.0
accumulator_max_pressure_ratio: 4.0
cavitation_floor_pa: 100000.0
