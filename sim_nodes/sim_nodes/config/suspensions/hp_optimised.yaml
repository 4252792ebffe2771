# Optimised hydro-pneumatic suspension: Table 7, "final design parameters" column.
type: hydropneumatic
piston_rod_diameter_m: 0.045        # d1
bore_diameter_m: 0.080              # d2
orifice_4_diameter_m: 0.0055        # dz, thick-walled (turbulent)
orifice_6_7_diameter_m: 0.0045      # dj, slender (laminar)
precharge_pressure_pa: 12.0e+6      # P0, accumulator precharge
precharge_volume_m3: 4.0e-3         # V0
stroke_m: 0.600                     # S
# Not in the paper (assumptions, see sim_nodes/hydropneumatic.py):
orifice_6_7_length_m: 0.020
polytropic_index: 1.4               # r0 (Eq. 3)
discharge_coefficient: 0.82         # Cq (Eq. 4)
oil_density_kg_per_m3: 870.0
oil_viscosity_pa_s: 0.040
levelling_time_constant_s: 20.0
