"""ballast node in the loop of ballast's simulated robot, for ``ros2 launch`` (ROS 2 Jazzy):

    ros2 launch examples/ros2/closed_loop.launch.py scenario:=late-brake

Against a real robot, launch only the node (``robot:=false``) and remap its topics onto the
robot's (``ballast node --ros-args -r /odom:=/robot/odom ...`` or the node's ``*_topic``
parameters). The simulated robot is the clock: the node runs on ``use_sim_time`` with it,
on the robot's clock without it.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, RegisterEventHandler, Shutdown
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration, PythonExpression


def generate_launch_description():
    scenario = LaunchConfiguration("scenario")
    robot = LaunchConfiguration("robot")
    out = LaunchConfiguration("out")
    sim_time = PythonExpression(["'true' if '", robot, "' == 'true' else 'false'"])
    node = ExecuteProcess(
        cmd=["ballast", "node", scenario, "--ros-args", "-p", ["use_sim_time:=", sim_time]],
        output="screen")
    sim_robot = ExecuteProcess(cmd=["ballast", "sim-robot", scenario, "--out", out],
                               output="screen", condition=IfCondition(robot))
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="late-brake"),
        DeclareLaunchArgument("robot", default_value="true",
                              description="start ballast sim-robot (false: a real robot)"),
        DeclareLaunchArgument("out", default_value="runs/late-brake-node"),
        node,
        sim_robot,
        # the drive over, everything stops (the node on its SIGINT)
        RegisterEventHandler(OnProcessExit(target_action=sim_robot, on_exit=[Shutdown()])),
    ])
