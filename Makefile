# vbench: two set-up commands, `make demo` and `make test`. Each creates .venv when missing.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean-venv

$(STAMP): requirements.lock requirements-test.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -r requirements.lock -r requirements-test.lock
	$(PY) -m pip install -q --no-deps -e .
	@touch $(STAMP)

demo: $(STAMP)
	@mkdir -p out
	$(VENV)/bin/vbench road check --class D --speed-kmh 15 --duration-s 200 --seed 1 \
	    --highpass-hz 0.1 --plot out/road_check_D_15kmh.png
	$(PY) -m analysis.suspension_curves out/suspension_curves.png
	@for s in air_spring hp_original hp_optimised; do \
	    $(VENV)/bin/vbench simulate --suspension $$s --road D --speed-kmh 15 --duration-s 200 \
	        --seed 1 --highpass-hz 0.1 || exit 1; done

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) tests/bench/bench_road.py
	$(PY) tests/bench/bench_sim.py

clean-venv:
	rm -rf $(VENV)
