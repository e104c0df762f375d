# Two commands do all set-up on a fresh machine:
#   make demo   runs the main job
#   make test   runs the test suite (what .ci/run calls)
# Each bootstraps .venv from the pinned requirements and installs the five packages.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
PACKAGES := flap_msgs_py flap_sim flap_control flap_bridge flap_tools
# Debian packages the project needs at run time (offscreen rendering for `flap render`).
APT_PACKAGES := libosmesa6 libgl1 libegl1
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
PYTEST_ARGS ?=

.PHONY: all demo test test-fast apt venv clean

all: test

$(VENV)/.apt-stamp:
	@mkdir -p $(VENV)
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi
	@touch $@

$(VENV)/.stamp: requirements.txt constraints.txt $(VENV)/.apt-stamp $(foreach p,$(PACKAGES),ros2_ws/src/$(p)/setup.py)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --disable-pip-version-check -r requirements.txt -c constraints.txt
	@for p in $(PACKAGES); do \
	  $(PIP) install -q --disable-pip-version-check --no-deps --no-build-isolation -e ros2_ws/src/$$p || exit 1; \
	done
	@# setup.cfg puts console scripts where `ros2 run` looks ($$prefix/lib/<pkg>/<exe>); expose `flap` on bin/
	@ln -sf ../lib/flap_tools/flap $(VENV)/bin/flap
	@# compile the numba kernels now (cached beside the sources), not at the first flight
	$(VENV)/bin/flap warmup
	@touch $@

venv: $(VENV)/.stamp

test: $(VENV)/.stamp
	$(PY) -m pytest $(PYTEST_ARGS)

test-fast: $(VENV)/.stamp
	$(PY) -m pytest -m "not slow" $(PYTEST_ARGS)

demo: $(VENV)/.stamp
	$(VENV)/bin/flap demo

clean:
	rm -rf $(VENV) ros2_ws/build ros2_ws/install ros2_ws/log
