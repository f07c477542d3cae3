# Two commands on a fresh machine: `make demo` (the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp

.PHONY: venv test demo bench clean

venv: $(STAMP)

$(STAMP): requirements/lock.txt setup.py setup.cfg scripts/make_venv.sh
	PYTHON=$(PYTHON) scripts/make_venv.sh $(VENV)

# Unit tests on both cores (pytest-xdist; a module marked xdist_group runs on one worker, so
# its module fixture runs once), then the ROS 2 integration tests one at a time (they time
# real processes).
test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadgroup -m "not integration" test
	$(PY) -m pytest -q -m integration test

# The ROS 2 stack: observer + computed torque, demanding profile; DEMO_ARGS=--real-time for wall-clock.
demo: $(STAMP)
	$(VENV)/bin/dd2lm demo $(DEMO_ARGS)

bench: $(STAMP)
	$(PY) -m bench

clean:
	rm -rf $(VENV) build *.egg-info
