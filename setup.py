"""ament_python package furl_twin: also an ordinary pip-installable package."""
from glob import glob

from setuptools import find_packages, setup

package_name = "furl_twin"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench", "bench.*"]),
    package_data={"furl_twin": ["data/*", "data/**/*"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.json")),
        ("share/" + package_name + "/config/airfoils", glob("config/airfoils/*")),
        ("share/" + package_name + "/config/swrt", glob("config/swrt/*")),
        ("share/" + package_name + "/config/monitor", glob("config/monitor/*")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/urdf", glob("urdf/*.urdf")),
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy>=2.0",
        "scipy>=1.12",
        "threadpoolctl>=3.5",  # one BLAS thread for the constrained fields' small factors (wind/constrained.py)
        "numba>=0.60",
        "pyyaml>=6.0",
        "zstandard>=0.22",  # MCAP chunk compression (io/bag/_mcapfile.py)
        "lz4>=4.3",  # lz4 MCAP chunks, read (io/bag/_mcapfile.py)
        "rosbags>=0.10",
        "weio>=2.0",
        "matplotlib>=3.8",
        "rich>=13",
        "dask[distributed]>=2024.1",
        "rerun-sdk==0.41.0",
        "ros-rclpy",
        "ros-rmw-fastrtps-cpp",
        "ros-sensor-msgs",
        "ros-std-msgs",
        "ros-geometry-msgs",
        "ros-rcl-interfaces",
        "ros-std-srvs",
        "ros-diagnostic-msgs",
        "ros-visualization-msgs",
        "ros-rosgraph-msgs",
    ],
    extras_require={
        "dev": [
            "pytest>=8",
            "mcap>=1.2",  # the independent MCAP reader and writer the tests hold the project's bags to
            "mcap-ros2-support>=0.5",
            "pytest-xdist>=3.5",
            "hypothesis>=6",
            "colcon-common-extensions",
            "ros-ament-package",
        ],
    },
    zip_safe=False,
    maintainer="furl_twin developers",
    maintainer_email="furl-twin@example.org",
    description="ROS 2 digital twin of a small wind turbine's furling system",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "furl-twin = furl_twin.cli.main:main",
            "sim = furl_twin.ros.entry:sim_main",
            "wind = furl_twin.ros.entry:wind_main",
            "recorder = furl_twin.ros.entry:recorder_main",
            "monitor = furl_twin.cli.cmd_monitor:ros_main",
        ],
    },
)
