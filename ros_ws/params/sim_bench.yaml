# Parameters of the simulated bench (sim_nodes/bench_node.py), standard ros__parameters form.
# Run: vbench-sim-bench --ros-args --params-file ros_ws/params/sim_bench.yaml
vbench_sim_bench:
  ros__parameters:
    suspension: "hp_original"   # shipped name (air_spring, hp_original, hp_optimised, linear) or YAML path
    vehicle_file: ""            # "" = shipped Table 1 quarter car
    actuator_file: ""           # "" = shipped servo actuator
    actuator_mode: ""           # "" = from the file; servo | ideal
    sensors_file: ""            # "" = shipped sensor models
    mode: "lockstep"            # lockstep | free_running
    fs_hz: 1000
    noise_seed: 1               # sensor noise stream (use the road seed to match `vbench simulate`)
