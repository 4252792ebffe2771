# Parameters of the safety supervisor (bench_nodes/supervisor.py).
vbench_supervisor:
  ros__parameters:
    limits_file: ""         # "" = the shipped bench_nodes/vbench_core/config/safety.yaml
    paced: true             # the real bench: stale sensors trip; `vbench run` sets false for the
                            # simulated bench (its loss is caught by the recorder's counts)
