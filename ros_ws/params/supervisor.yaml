# Parameters of the safety supervisor (bench_nodes/supervisor.py).
vbench_supervisor:
  ros__parameters:
    limits_file: ""         # "" = the shipped bench_nodes/config/safety.yaml
