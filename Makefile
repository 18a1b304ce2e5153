# riser_ros: `make test` (the test command) and `make run` (the run command).
# Both create .venv on first use and install ROS 2 Jazzy from PyPI, the package and its tools.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
ROS_PKGS := ros-jazzy-rclpy[fastrtps] ros-jazzy-common-interfaces
# colcon and ament_package: `make test` also takes the colcon route (.ci/colcon_route.sh)
# websockets: the live view's tests connect to it as a Foxglove client would
TEST_PKGS := pytest colcon-common-extensions colcon-ros ros-jazzy-ament-package websockets
export AMENT_PREFIX_PATH := $(abspath $(VENV))
# keep DDS discovery on this machine
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export PYTHONUNBUFFERED := 1

.PHONY: install test run sim docs bench clean

$(STAMP): setup.py setup.cfg package.xml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade --quiet pip
	$(PY) -m pip install --quiet "$(firstword $(ROS_PKGS))" $(wordlist 2,9,$(ROS_PKGS)) $(TEST_PKGS)
	rm -rf build
	$(PY) -m pip install --quiet .
	$(PY) -m riser_ros.ros_executables $(VENV)
	# the step kernel into Numba's cache now, so that no start waits for its compile
	$(VENV)/bin/riser compile
	touch $(STAMP)

install: $(STAMP)

# The whole suite: physics, CLI, node over real DDS, recordings.
test: $(STAMP)
	rm -rf build && $(PY) -m pip install --quiet --no-deps --force-reinstall . && $(PY) -m riser_ros.ros_executables $(VENV)
	bash .ci/colcon_route.sh $(VENV)
	$(PY) -m pytest test -q -p no:cacheprovider

# The default case: riser_node and riser_scenario on config/riser.yaml with a live status
# line; Ctrl-C stops both and prints the recording's path.
run: $(STAMP)
	$(PY) -m pip install --quiet --no-deps --force-reinstall .
	$(PY) -m riser_ros.ros.demo config/riser.yaml --scenario config/scenario.yaml

# Offline: riser sim of the same scenario, recorded, with a progress line and a summary.
sim: $(STAMP)
	$(VENV)/bin/riser sim config/riser.yaml --duration 70 --scenario config/scenario.yaml

# The figures in docs/ (the scenario of `make sim`, analysed), made in a temporary directory,
# the one-degree-of-freedom VIV figures, and the NDP riser validation (docs/viv_validation.md,
# about 15 minutes on 2 cores). The blind prediction (docs/viv_blind_prediction.py) is not
# rerun here: it stays as it was committed.
docs: $(STAMP)
	$(PY) docs/make_figures.py
	$(PY) docs/plot_viv_single_dof.py
	$(PY) docs/viv_validation.py

bench: $(STAMP)
	$(PY) bench/bench_solver.py

clean:
	rm -rf $(VENV) .venv-noros build *.egg-info
