# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""motion_node and airloads_node with the shipped parameter files.

    ros2 launch airfoil_ros airfoil.launch.py namespace:=wing1 rate_hz:=2000.0
        mcap_path:=bags/ input_mode:=joint_states

Both nodes start in ``namespace`` (topics, services and the diagnostics status
name follow it, so several wings run side by side); ``rate_hz`` applies to both;
``input_mode`` is the airloads_node's ``input_mode`` and the motion_node's
``output``. The default, ``joint_states``, is the demo's path: stamped samples
interpolated at t - input_delay, so the loads are the model's loads of the
motion; ``topics`` steps on the latest unstamped values whenever they arrived,
and its loads are off by as much as the inputs moved meanwhile (``airfoil-ros
bench --fidelity`` measures both). The aeroelastic loop (section_node +
airloads_node) is a launch file of its own beside this one.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

# name: (default, description)
ARGUMENTS = {
    'namespace': ('', 'namespace of both nodes, e.g. wing1'),
    'rate_hz': ('1000.0', 'model step and motion publication rate [Hz]'),
    'mcap_path': ('', "airloads_node MCAP log file or folder; '' = no log"),
    'input_mode': ('joint_states', 'joint_states (stamped samples: the demo path), '
                   'stamped or topics (unstamped: loads off by what the inputs moved '
                   'between arrival and tick): what motion_node publishes and airloads_node '
                   'subscribes to'),
}


def generate_launch_description():
    """Declare the arguments and the two nodes."""
    config = os.path.join(get_package_share_directory('airfoil_ros'), 'config')
    namespace = LaunchConfiguration('namespace')
    rate_hz = ParameterValue(LaunchConfiguration('rate_hz'), value_type=float)
    input_mode = ParameterValue(LaunchConfiguration('input_mode'), value_type=str)
    motion = Node(
        package='airfoil_ros', executable='motion_node', name='motion_node',
        namespace=namespace, output='screen',
        parameters=[os.path.join(config, 'demo_motion.yaml'),
                    {'rate_hz': rate_hz, 'output': input_mode}])
    airloads = Node(
        package='airfoil_ros', executable='airloads_node', name='airloads_node',
        namespace=namespace, output='screen',
        parameters=[os.path.join(config, 'airloads_node.yaml'),
                    {'rate_hz': rate_hz, 'input_mode': input_mode,
                     'mcap_path': ParameterValue(LaunchConfiguration('mcap_path'),
                                                 value_type=str)}])
    arguments = [DeclareLaunchArgument(name, default_value=default, description=text)
                 for name, (default, text) in ARGUMENTS.items()]
    return LaunchDescription([*arguments, motion, airloads])
