# Parameters of the recorder (bench_nodes/recorder.py). `vbench run` sets `bag` and
# `run_info_file` per run.
vbench_recorder:
  ros__parameters:
    bag: ""                 # bag folder to create (refused if it exists)
    run_info_file: ""       # YAML of run metadata (configs, road, seed, software)
    fs_hz: 1000             # sample rate of the streams (for gap detection)
    realtime_priority: false  # raise its priority (vbench_ros/priority.py): `vbench run --hardware`
