# Safety supervisor limits (bench_nodes/vbench_core/safety.py). Units are in the keys.
# Graded actions: beyond a *_warn_* limit the supervisor warns (logged and published in its
# status); beyond a *_trip_* limit it trips: the e-stop is latched and the actuator tapers back
# to neutral over the road node's estop_ramp_s. A trip stays latched until reset.
stroke_warn_m: 0.090              # |actuator position| (setpoint and feedback), of +/-0.100 m
stroke_trip_m: 0.098
velocity_warn_mps: 1.25           # |actuator velocity|: 90 % and 98 % of the envelope's
velocity_trip_mps: 1.36           # 1.387 m/s no-load velocity (envelope.yaml)
accel_warn_mps2: 29.4             # |sprung acceleration| 3 g, of the +/-5 g sensor
accel_trip_mps2: 44.1             # 4.5 g
# Suspension travel from the static reading of the pull-wire (its offset); the wire spans
# 0..0.25 m around an offset of 0.125 m.
wire_offset_m: 0.125
travel_warn_m: 0.100
travel_trip_m: 0.115
# Tyre unloading (wheel lift-off): tyre extension from the pull-rod's static reading. The
# static tyre deflection is 44 mm (26.5 kN on 6e5 N/m): warn at 68 %, trip at 91 % unloaded.
rod_offset_m: 0.050
tyre_unload_warn_m: 0.030
tyre_unload_trip_m: 0.040
stale_trip_s: 0.500               # a sensor this far behind the setpoints (sample time), and
                                  # silent as long (wall clock), trips; so does a sensor sample
                                  # whose stamp-to-take delay exceeds its stream's least by
                                  # this much (the supervisor's view of the bench is that old)
silence_trip_s: 1.0               # no sensor sample for this long (wall clock) while setpoints
                                  # still arrive trips
saturation_action: trip           # trip | warn, for any saturated sensor sample
