# Original hydro-pneumatic suspension: Table 1 (the design before optimisation).
type: hydropneumatic
piston_rod_diameter_m: 0.035        # d1
bore_diameter_m: 0.063              # d2
orifice_4_diameter_m: 0.003         # dz, thick-walled (turbulent)
orifice_6_7_diameter_m: 0.003       # dj, slender (laminar)
precharge_pressure_pa: 12.0e+6      # P0, accumulator precharge
precharge_volume_m3: 2.5e-3         # V0
stroke_m: 0.600                     # S
# Not in the paper (assumptions, see sim_nodes/hydropneumatic.py):
orifice_6_7_length_m: 0.020
polytropic_index: 1.4               # r0 (Eq. 3)
discharge_coefficient: 0.82         # Cq (Eq. 4)
oil_density_kg_per_m3: 870.0
oil_viscosity_pa_s: 0.040
levelling_time_constant_s: 20.0
