"""`ros2 launch softbo_bringup softbo.launch.py [backend:=urscript] [params_file:=...]`

The same graph as the `bringup` executable (both read softbo_bringup.graph), for ROS 2
installs that have launch (the lab). backend:=mujoco (default) runs the simulated lab;
backend:=urscript drives a real UR5 with the same optimiser and parameter file.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from softbo_bringup.graph import BACKENDS, build_graph, default_params_file, large_frames_env


def _nodes(context):
    backend = LaunchConfiguration("backend").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    run_dir = LaunchConfiguration("run_dir").perform(context) or None
    fake = LaunchConfiguration("fake_controller").perform(context).lower() in ("1", "true", "yes")
    actions = [SetEnvironmentVariable(k, v) for k, v in large_frames_env().items()]
    for spec in build_graph(backend, run_dir=run_dir, fake_controller=fake):
        if not spec.ros_node:
            from launch.actions import ExecuteProcess
            from ament_index_python.packages import get_package_prefix
            import os
            exe = os.path.join(get_package_prefix(spec.package), "lib", spec.package, spec.executable)
            actions.append(ExecuteProcess(cmd=[exe, *spec.args], name=spec.name, output="screen",
                                          respawn=spec.respawn))
            continue
        actions.append(Node(
            package=spec.package, executable=spec.executable, name=spec.name, output="screen",
            parameters=[params_file, spec.parameters], respawn=spec.respawn, respawn_delay=2.0))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("backend", default_value="mujoco", choices=list(BACKENDS),
                              description="mujoco: simulated lab; urscript: a real UR5"),
        DeclareLaunchArgument("params_file", default_value=default_params_file(),
                              description="the shared ROS parameter file of all nodes"),
        DeclareLaunchArgument("run_dir", default_value="",
                              description="campaign folder for the bag and result (default: the optimiser's)"),
        DeclareLaunchArgument("fake_controller", default_value="false",
                              description="with backend:=urscript, also start the fake UR controller"),
        OpaqueFunction(function=_nodes),
    ])
