#!/usr/bin/env bash
# The route a ROS user takes, tested: a colcon workspace holding this checkout, `colcon build`,
# `. install/setup.bash`, the executables run from the install, `colcon test` +
# `colcon test-result`. Called by `make test`; needs colcon, colcon-ros and ament_package in
# the venv (the Makefile installs them).
#
#   .ci/colcon_route.sh [VENV]      (default .venv; the workspace is build/colcon_ws)
#
# `colcon test` runs a selection (COLCON_TESTS below): the tests about what colcon installs
# and runs (config files, launch file, README commands, scenario file, the layering, the node
# and scenario over DDS). `make test` runs the whole suite with pytest just after, so running
# all of it a second time here would add ~3.5 min and check nothing new: colcon's pytest
# imports the same sources. A plain `colcon test` (no --pytest-args) runs the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
VENV=$(cd "${1:-.venv}" && pwd)
WS=$REPO/build/colcon_ws
COLCON_TESTS="test/test_config.py test/test_node_launch.py test/test_readme.py
  test/test_scenario.py test/test_layers_without_ros.py test/test_node_scenario.py"

# colcon builds with the interpreter it runs in: the venv's, which holds rclpy
export PATH="$VENV/bin:$PATH"
# PyPI's ROS lives in the venv (a full ROS install: `. /opt/ros/jazzy/setup.bash` instead)
export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:-$VENV}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# the checkout must not shadow the install
unset PYTHONPATH

rm -rf "$WS"
mkdir -p "$WS/src"
ln -s "$REPO" "$WS/src/riser_ros"
cd "$WS"
echo "colcon route: colcon build in $WS"
colcon --log-base log build --packages-select riser_ros --event-handlers console_cohesion- \
  > build.out 2>&1 || { cat build.out; echo "colcon route: colcon build failed"; exit 1; }

# colcon's setup scripts read unset variables
set +u
# shellcheck disable=SC1091
. install/setup.bash
set -u

# docs/install.md's optional step: the step kernel into the install's Numba cache (else the first
# start steps with numpy while a background process compiles it)
"$WS/install/riser_ros/lib/riser_ros/riser" compile > compile.out 2>&1 \
  || { cat compile.out; echo "colcon route: riser compile failed"; exit 1; }

python "$REPO/.ci/installed_node_check.py" "$WS/install"

echo "colcon route: colcon test ($(echo $COLCON_TESTS | wc -w) files)"
# shellcheck disable=SC2086
colcon --log-base log test --packages-select riser_ros --return-code-on-test-failure \
  --event-handlers console_cohesion- --pytest-args $COLCON_TESTS > test.out 2>&1 \
  || { cat test.out log/latest_test/riser_ros/stdout_stderr.log 2>/dev/null || true
       echo "colcon route: colcon test failed"; exit 1; }
colcon test-result --test-result-base build --verbose | tee test-result.out
summary=$(grep -E '^Summary: [0-9]+ tests' test-result.out || true)
tests=$(echo "$summary" | sed -E 's/^Summary: ([0-9]+) tests.*/\1/')
if [[ -z "$summary" || "$tests" -eq 0 ]]; then
  echo "colcon route: colcon test ran no test"
  exit 1
fi
echo "colcon route: passed (colcon test ran $tests tests)"
