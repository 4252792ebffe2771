# Parameters of the road node (bench_nodes/road_node.py), standard ros__parameters form.
# Run: vbench-road-node --ros-args --params-file ros_ws/params/road_node.yaml
vbench_road:
  ros__parameters:
    road_class: "D"          # ISO 8608 class A-H ("" to use gd_n0_m3)
    gd_n0_m3: 0.0            # custom Gd(n0) in m^3 (0 = use road_class)
    waviness: 2.0
    speed_kmh: 10.0
    duration_s: 200.0
    seed: 1
    method: "spectral"       # spectral | filtered (Eq. 7)
    fs_hz: 1000
    highpass_hz: 0.1         # 0 = none
    band_lo_cpm: 0.011       # the ISO 8608 band (cycles/m)
    band_hi_cpm: 2.83
    ramp_in_s: 2.0
    ramp_out_s: 2.0
    stop_ramp_s: 2.0         # stop service / SIGINT
    estop_ramp_s: 0.5        # e-stop and envelope-guard trips
    envelope_file: ""        # "" = the shipped bench_nodes/vbench_core/config/envelope.yaml
    rate: 1.0                # 1.0 = real time
    min_subscribers: 1
    subscriber_timeout_s: 120.0   # the first run on a machine compiles the bench kernel
    flow_window: 0           # > 0: accelerated lockstep, at most this many samples ahead of feedback
    recorder_lead: 5000      # lockstep: at most this many samples ahead of the recorder
    wait_recorder: false     # true: wait until the recorder has discovered every stream publisher
    drive_file: ""           # a drive file (t_s,w_m[,w_dot_mps]) played instead of the road
    drive_sha256: ""         # if set, the drive file must have this SHA-256
