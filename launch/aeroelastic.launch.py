# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The aeroelastic loop: section_node and airloads_node (joint_states input) over DDS.

    ros2 launch airfoil_ros aeroelastic.launch.py speed:=36.0 namespace:=wing1

section_node takes Hodges & Pierce's section (``config/sections/hodges_pierce.yaml``);
airloads_node gets the matching kinematics: chord 2 b, ``pitch_axis`` = (1 + a)/2,
the plunge joint, one tick of ``input_delay``, linear interpolation (the loop model's
first-order hold). ``airfoil-ros flutter`` gives the
flutter speed (33.3 m/s for the shipped section); call ``section_node/perturb``
(std_srvs/Trigger) to kick the section.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
import yaml

# name: (default, description)
ARGUMENTS = {
    'namespace': ('', 'namespace of both nodes'),
    'speed': ('30.0', 'flow speed [m/s] (section_node; its Mach number drives airloads_node)'),
    'rate_hz': ('1000.0', 'tick rate of both nodes [Hz]'),
    'mcap_path': ('', "airloads_node MCAP log file or folder; '' = no log"),
}


def generate_launch_description():
    """Declare the arguments and the two nodes."""
    config = os.path.join(get_package_share_directory('airfoil_ros'), 'config')
    with open(os.path.join(config, 'sections/hodges_pierce.yaml')) as stream:
        section = yaml.safe_load(stream)['/**']['ros__parameters']
    namespace = LaunchConfiguration('namespace')
    rate_hz = ParameterValue(LaunchConfiguration('rate_hz'), value_type=float)
    section_node = Node(
        package='airfoil_ros', executable='section_node', name='section_node',
        namespace=namespace, output='screen',
        parameters=[os.path.join(config, 'sections/hodges_pierce.yaml'), {
            'rate_hz': rate_hz,
            'speed': ParameterValue(LaunchConfiguration('speed'), value_type=float)}])
    airloads_node = Node(
        package='airfoil_ros', executable='airloads_node', name='airloads_node',
        namespace=namespace, output='screen',
        parameters=[os.path.join(config, 'airloads_node.yaml'), {
            'rate_hz': rate_hz, 'input_mode': 'joint_states', 'plunge_joint': 'plunge',
            'chord': 2.0 * section['semichord'], 'pitch_axis': (1.0 + section['a']) / 2.0,
            'speed_of_sound': section['speed_of_sound'], 'input_delay': 0.001,
            # the loop model of `airfoil-ros flutter` (first-order hold between ticks)
            'interpolation': 'linear',
            'mcap_path': ParameterValue(LaunchConfiguration('mcap_path'), value_type=str)}])
    arguments = [DeclareLaunchArgument(name, default_value=default, description=text)
                 for name, (default, text) in ARGUMENTS.items()]
    return LaunchDescription([*arguments, section_node, airloads_node])
