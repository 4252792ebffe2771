# Original hydro-pneumatic suspension: Table 1 (the design before optimisation).
type: hydropneumatic
piston_rod_diameter_m: 0.035        # d1
bore_diameter_m: 0.063              # d2
orifice_4_diameter_m: 0.003         # dz, thick-walled
orifice_6_7_diameter_m: 0.003       # dj, slender
precharge_pressure_pa: 12.0e+6      # P0, accumulator precharge
precharge_volume_m3: 2.5e-3         # V0
stroke_m: 0.600                     # S
# Not in the paper (assumptions, see sim_nodes/vbench_physics/hydropneumatic.py):
statics: load_levelled              # P0, V0 = precharge; the height valve sets P_s by the load
orifice_6_7_length_m: 0.020         # slender holes through the piston / valve block
orifice_minor_loss_coefficient: 1.5 # K of orifices 6, 7: entry 0.5 + exit 1.0 (Idelchik)
polytropic_index: 1.4               # r0 (Eq. 3)
discharge_coefficient: 0.82         # Cq (Eq. 4): the short-tube value
oil_density_kg_per_m3: 870.0        # ISO VG 46 mineral oil
oil_viscosity_pa_s: 0.040           # ISO VG 46 near 40 C (46 mm^2/s x 870 kg/m^3)
levelling_time_constant_s: 0.0      # height valve 8 (an on-off valve) closed during a run
# Hardware limits (sim_nodes/vbench_physics/limits.py), each a constraint of `vbench optimise suspension`:
rated_pressure_pa: 31.5e+6          # gauge. ISO 3322's 31.5 MPa nominal step: the usual rating
                                    # of welded mobile cylinders, below the 33 MPa of the common
                                    # bladder accumulators (e.g. 330 bar series). 25 MPa would
                                    # fail Table 1 at rest (24.5 MPa static under load levelling).
rod_pin_length_m: 1.15              # pin to pin at ride height (mid-stroke): retracted length
                                    # 0.85 m (600 mm stroke + 250 mm for caps, piston, gland and
                                    # eyes) + 300 mm out
rod_extension_m: 0.40               # rod outside the barrel at ride height: 300 mm + 100 mm to its eye
tube_allowable_stress_pa: 160.0e+6  # barrel wall by Barlow at the rating (E355 tube, yield 355 MPa)
rod_youngs_modulus_pa: 210.0e+9     # steel
buckling_safety_factor: 3.0         # on the stepped column's critical load (ISO/TS 13725 practice)
accumulator_max_pressure_ratio: 4.0 # bladder accumulator: highest gas pressure <= 4 x precharge
cavitation_floor_pa: 1.0e+5         # absolute: air release of oil saturated at 1 atm
