# Sensor models of the bench (Table 4). Units in the keys. Readings are what the sensors report,
# in SI units: the accelerometer gives the sprung mass's vertical acceleration (gravity removed);
# the pull-wire across the suspension and the pull-rod across the tyre give lengths from their
# zero, i.e. mounting offset + relative displacement (extension positive).
accel_range_mps2: 49.03325          # +/-5 g
accel_noise_density_mps2_per_rthz: 9.81e-4   # 100 ug/sqrt(Hz)
accel_adc_bits: 16
wire_range_m: 0.250                 # pull-wire, 0..250 mm
wire_offset_m: 0.125                # static reading (mid-range)
wire_noise_m: 2.0e-5
wire_adc_bits: 16
rod_range_m: 0.100                  # pull-rod, 0..100 mm
rod_offset_m: 0.050
rod_noise_m: 1.0e-5
rod_adc_bits: 16
