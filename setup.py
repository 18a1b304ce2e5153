"""riser_ros: ament_python package (colcon) that also installs with pip."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "riser_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench"]),
    # the run format's message definitions, for environments without ROS message packages
    package_data={"riser_ros.recording": ["message_definitions.json"],
                  "riser_ros.model.fatigue": ["sn_curves_dnv.csv"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/security", glob("config/security/*.xml")),
        # the Foxglove layout of the live view (docs/node.md, "Watching it live")
        (f"share/{PACKAGE}/config/foxglove", glob("config/foxglove/*.json")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "PyYAML", "mcap", "mcap-ros2-support",
                      "zstandard", "lz4", "matplotlib", "rainflow",
                      # the compiled step kernel (solver.kernel: compiled)
                      "numba",
                      # riser sweep: the Dask engine, and Parquet for its results table
                      "dask[distributed]", "pyarrow",
                      # the live view: Foxglove WebSocket server (live.enabled, --live)
                      "foxglove-sdk"],
    # colcon runs `colcon test` with pytest only when pytest is a declared test dependency
    # (otherwise it falls back to unittest and finds no test); package.xml has the test_depend
    # websockets: the live view's tests speak the Foxglove WebSocket protocol with it
    extras_require={"test": ["pytest", "websockets"]},
    zip_safe=True,
    maintainer="riser_ros developers",
    maintainer_email="maintainers@users.noreply.riserros.example",
    description="Real-time finite-element digital twin of a top-tensioned marine riser",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            # through riser_ros.ros.startup: Ctrl-C while Python imports ends them quietly
            "riser = riser_ros.ros.startup:riser",
            "riser_node = riser_ros.ros.startup:riser_node",
            "riser_scenario = riser_ros.ros.startup:riser_scenario",
        ],
    },
)
