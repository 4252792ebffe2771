# Air spring of the comparison test: Table 5.
type: air_spring
static_height_m: 0.380
static_gauge_pressure_pa: 0.518e+6
main_volume_m3: 19.1e-3
auxiliary_volume_m3: 19.1e-3
orifice_diameter_m: 0.0045
# Not in the paper (assumptions, see sim_nodes/vbench_physics/air_spring.py):
polytropic_index: 1.4
discharge_coefficient: 0.62           # sharp-edged drilled hole (sim_nodes/vbench_physics/air_spring.py)
travel_m: 0.200                     # end stops at +/-100 mm from the static height
rated_gauge_pressure_pa: 1.0e+6      # 10 bar: typical maximum of heavy-duty rolling-lobe springs
