"""Launch the twin for a ROS 2 install: sim + wind, optionally the recorder and robot_state_publisher.

    ros2 launch furl_twin furl_twin.launch.py
    ros2 launch furl_twin furl_twin.launch.py config:=/path/to/turbine.yaml wind:=turbulent:10,0.15,3
    ros2 launch furl_twin furl_twin.launch.py fast:=true record:=true bag:=/tmp/run.mcap
    ros2 launch furl_twin furl_twin.launch.py robot_state_publisher:=true urdf:=<share>/furl_twin/urdf/swrt.urdf
    ros2 launch furl_twin furl_twin.launch.py monitor:=true thresholds:=/path/to/thresholds.yaml

`fast:=true` runs the sim as fast as possible in lockstep on /clock, with the wind node and the
recorder on sim time, so the recording equals an offline `furl-twin run` of the same wind.
`monitor:=true` adds the monitor (docs/monitor.md) on the sim's /joint_states and /wind.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import Command, LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    share = FindPackageShare("furl_twin")
    arg = LaunchConfiguration
    fast = PythonExpression(["'", arg("fast"), "'.lower() == 'true'"])
    mode = PythonExpression(["'fast' if '", arg("fast"), "'.lower() == 'true' else 'realtime'"])
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value=PathJoinSubstitution([share, "config", "paper.yaml"]),
                              description="turbine config (a ROS 2 params file)"),
        DeclareLaunchArgument("wind", default_value="sine:10,3,50", description="WIND SPEC of the wind node"),
        DeclareLaunchArgument("rate_hz", default_value="100.0", description="sim and wind rate [Hz]"),
        DeclareLaunchArgument("fast", default_value="false", description="as fast as possible on /clock"),
        DeclareLaunchArgument("record", default_value="false", description="start the recorder"),
        DeclareLaunchArgument("bag", default_value="", description="bag path (default furl_twin_<time>/)"),
        DeclareLaunchArgument("robot_state_publisher", default_value="false",
                              description="publish TF from /joint_states with the URDF"),
        DeclareLaunchArgument("monitor", default_value="false", description="start the monitor beside the sim"),
        DeclareLaunchArgument("thresholds", default_value="", description="the monitor's thresholds (furl-twin monitor --learn)"),
        DeclareLaunchArgument("urdf", default_value=PathJoinSubstitution([share, "urdf", "paper.urdf"]),
                              description="URDF for robot_state_publisher"),
        Node(package="furl_twin", executable="sim", name="furl_twin_sim", output="screen",
             parameters=[{"config": arg("config"), "mode": mode,
                          "rate_hz": ParameterValue(arg("rate_hz"), value_type=float),
                          "wait_subscribers": ParameterValue(
                              PythonExpression(["1 if '", arg("record"), "'.lower() == 'true' else 0"]), value_type=int)}]),
        Node(package="furl_twin", executable="wind", name="furl_twin_wind", output="screen",
             parameters=[{"spec": arg("wind"), "rate_hz": ParameterValue(arg("rate_hz"), value_type=float),
                          "use_sim_time": ParameterValue(fast, value_type=bool)}]),
        Node(package="furl_twin", executable="recorder", name="furl_twin_recorder", output="screen",
             condition=IfCondition(arg("record")),
             parameters=[{"path": arg("bag"), "use_sim_time": ParameterValue(fast, value_type=bool)}]),
        Node(package="furl_twin", executable="monitor", name="furl_twin_monitor", output="screen",
             condition=IfCondition(arg("monitor")),
             parameters=[{"config": arg("config"), "thresholds": arg("thresholds")}]),
        Node(package="robot_state_publisher", executable="robot_state_publisher", output="screen",
             condition=IfCondition(arg("robot_state_publisher")),
             parameters=[{"robot_description": ParameterValue(Command(["cat ", arg("urdf")]), value_type=str)}]),
    ])
