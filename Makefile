# vbench: two set-up commands, `make demo` and `make test`. Each creates .venv when missing.
PYTHON ?= python3.11
SHELL  := /bin/bash
.SHELLFLAGS := -o pipefail -c  # a failing step before a | tee fails the target
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test test-fast lint bench clean-venv reference-bags

$(STAMP): requirements.lock requirements-test.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -r requirements.lock -r requirements-test.lock
	$(PY) -m pip install -q --no-deps -e .
	@# the ROS package folders on the path too: from the repo root, bench_nodes/ and sim_nodes/
	@# would otherwise read as namespace packages of those names (lint-imports, any script)
	printf '%s\n' "$(CURDIR)/bench_nodes" "$(CURDIR)/sim_nodes" \
	    > "$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/vbench-floors.pth"
	@touch $(STAMP)

# The main job: the paper's Table 9 campaign through real ROS processes (accelerated lockstep on
# the simulated bench), the comparison report, the check against the offline simulator, and an
# .rrd of the three runs. Every demo writes new folders (nothing is overwritten).
DEMO_ID := $(shell date +%Y%m%d-%H%M%S)
DEMO_OUT := out/demo-$(DEMO_ID)
DEMO_BAGS := bags/demo-$(DEMO_ID)
# the campaign (its folder is its name, the file's stem); the smoke test uses reference.yaml
DEMO_CAMPAIGN ?= ros_ws/campaigns/paper_table9.yaml
DEMO_NAME := $(basename $(notdir $(DEMO_CAMPAIGN)))

demo: $(STAMP)
	@mkdir -p $(DEMO_OUT) $(DEMO_BAGS)
	$(VENV)/bin/vbench road check --class D --speed-kmh 26 --duration-s 200 --seed 1 \
	    --highpass-hz 0.2 --plot $(DEMO_OUT)/road_check_D_26kmh.png
	$(PY) -m analysis.suspension_curves $(DEMO_OUT)/suspension_curves.png
	$(PY) -m vbench_physics.model  # compile the bench kernel into numba's cache once
	$(VENV)/bin/vbench campaign $(DEMO_CAMPAIGN) --out $(DEMO_BAGS)
	$(VENV)/bin/vbench compare $(DEMO_BAGS)/$(DEMO_NAME) --report $(DEMO_OUT)/report \
	    | tee $(DEMO_OUT)/table9.txt
	$(PY) -m analysis.agreement $(DEMO_BAGS)/$(DEMO_NAME) | tee $(DEMO_OUT)/agreement.txt
	$(VENV)/bin/vbench view $(DEMO_BAGS)/$(DEMO_NAME)/air_spring \
	    $(DEMO_BAGS)/$(DEMO_NAME)/hp_original $(DEMO_BAGS)/$(DEMO_NAME)/hp_optimised \
	    --rrd $(DEMO_OUT)/campaign.rrd
	@echo ""
	@echo "bags:        $(DEMO_BAGS)/$(DEMO_NAME)/{air_spring,hp_original,hp_optimised}"
	@echo "table 9:     $(DEMO_OUT)/table9.txt"
	@echo "report:      $(DEMO_OUT)/report/report.md (+ PNG figures)"
	@echo "vs simulate: $(DEMO_OUT)/agreement.txt"
	@echo "rerun:       $(DEMO_OUT)/campaign.rrd  (open with: $(VENV)/bin/rerun $(DEMO_OUT)/campaign.rrd)"
	@echo "road check:  $(DEMO_OUT)/road_check_D_26kmh.png; curves: $(DEMO_OUT)/suspension_curves.png"

# Regenerate the committed reference campaign bags/reference/ (ros_ws/campaigns/reference.yaml)
# with the current code, after a change to the physics or the bag format. The new campaign is
# recorded beside the old one and swapped in only when it completed.
reference-bags: $(STAMP)
	rm -rf bags/.reference-new
	$(PY) -m vbench_physics.model  # compile the bench kernel into numba's cache once
	ROS_AUTOMATIC_DISCOVERY_RANGE=$${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST} \
	    $(VENV)/bin/vbench campaign ros_ws/campaigns/reference.yaml --out bags/.reference-new
	rm -rf bags/reference
	mv bags/.reference-new/reference bags/reference
	rmdir bags/.reference-new

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/lint-imports

# two pytest-xdist workers (one per core of the dev machine), each on its own ROS domains
TEST_WORKERS ?= 2

test: lint
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup --durations=15

# for iteration: the pure floors, without the tests that start ROS processes or are slow
# (CI runs `make test`, all of them)
test-fast: lint
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup -m "not slow and not ros" --durations=10

bench: $(STAMP)
	$(PY) tests/bench/bench_road.py
	$(PY) tests/bench/bench_sim.py
	$(PY) tests/bench/bench_loader.py
	$(PY) tests/bench/bench_recorder.py
	$(PY) tests/bench/bench_run.py startup --repeat 5
	$(PY) tests/bench/bench_run.py speed --duration-s 200
	$(PY) tests/bench/bench_run.py stress --repeat 3 --duration-s 200
	$(PY) tests/bench/bench_replay.py --repeat 3
	$(PY) tests/bench/bench_realtime.py --duration-s 200
	$(PY) tests/bench/bench_spurious_trips.py --runs 20 --duration-s 30

clean-venv:
	rm -rf $(VENV)
