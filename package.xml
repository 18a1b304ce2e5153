<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>riser_ros</name>
  <version>0.1.0</version>
  <description>Real-time finite-element digital twin of a top-tensioned marine riser with internal
    flow, Morison drag and wake-oscillator VIV; publishes displacements, moments and tension and
    records every run to MCAP.</description>
  <maintainer email="maintainers@users.noreply.riserros.example">riser_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <!-- mcap (and mcap-ros2-support, an optional decoder) come from PyPI; on a distro whose rosdep
       lacks python3-mcap, `pip install mcap mcap-ros2-support` provides them -->
  <exec_depend>python3-mcap</exec_depend>
  <!-- rainflow (ASTM E1049-85 cycle counting, for fatigue) comes from PyPI: `pip install rainflow` -->
  <!-- numba (the compiled step kernel, solver.kernel: compiled) comes from PyPI: `pip install numba`
       (rosdep key python3-numba where the distro has it) -->
  <!-- dask[distributed] (the `riser sweep` engine) and pyarrow (its Parquet table) come from PyPI:
       `pip install "dask[distributed]" pyarrow`; only `riser sweep` needs them -->
  <!-- foxglove-sdk (the live view's WebSocket server: live.enabled, and the live option of riser
       sim and riser replay) comes from PyPI: `pip install foxglove-sdk`; websockets (its tests'
       client) too: `pip install websockets`. (No double hyphen may stand in an XML comment.) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
