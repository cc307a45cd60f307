# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The package's ROS interface as names: topics, services, message fields, stamps, keys.

No ROS import: the nodes, the log and replay, the tools and the tests take the
names from here, so a topic or a field is spelt once.

==========================  ==============================  ============================
name                        value                           what
==========================  ==============================  ============================
``TOPIC_INPUTS``            alpha, q, mach                  ``std_msgs/Float64`` inputs
``STAMPED_INPUTS_TOPIC``    inputs                          stamped ``JointState`` inputs
``JOINT_STATES_TOPIC``      joint_states                    ros2_control joint states
``AIRLOADS_TOPIC``          airloads                        the combined ``JointState``
``LOAD_TOPICS``             cn, cm, cc, cd                  the four ``Float64`` loads
``WRENCH_TOPIC``            wrench                          ``WrenchStamped`` [N, N m]
``DIAGNOSTICS_TOPIC``       /diagnostics                    ``DiagnosticArray``
==========================  ==============================  ============================
"""

# --- topics and services ----------------------------------------------------------------

TOPIC_INPUTS = ('alpha', 'q', 'mach')
STAMPED_INPUTS_TOPIC = 'inputs'
JOINT_STATES_TOPIC = 'joint_states'
MACH_TOPIC = 'mach'
AIRLOADS_TOPIC = 'airloads'
LOAD_TOPICS = ('cn', 'cm', 'cc', 'cd')
WRENCH_TOPIC = 'wrench'
DIAGNOSTICS_TOPIC = '/diagnostics'
CLOCK_TOPIC = '/clock'
RESET_SERVICE = '~/reset'            # airloads_node: the model returns to its initial state
PERTURB_SERVICE = '~/perturb'        # section_node: the perturb_* parameters are added
# Requests a service queues before the oldest are dropped (rclpy's default depth 10
# answered 10 of a burst of 1000 calls); a client sending bursts sizes its own.
SERVICE_QUEUE = 1000

# --- message fields ---------------------------------------------------------------------

# The combined message: JointState.name holds these labels, JointState.position the
# values (SI units), header.stamp the instant the loads belong to, frame_id AIRLOADS_FRAME.
AIRLOADS_FIELDS = ('alpha', 'q', 'mach', 'cn', 'cm', 'cc', 'cd')
# Appended to AIRLOADS_FIELDS when the node runs the stall model (model.stall).
STALL_FIELDS = ('f_lagged', 'cn_vortex')
AIRLOADS_FRAME = 'airfoil'
# The stamped inputs' JointState names (q may be left out with q_source:=derivative).
STAMPED_INPUT_NAMES = ('alpha', 'mach', 'q')
# section_node: its joints (pitch [rad], plunge [m, up]) and the loads it reads.
SECTION_JOINTS = ('pitch', 'plunge')
SECTION_LOAD_FIELDS = ('cn', 'cm')

# --- stamps -----------------------------------------------------------------------------

NS_PER_S = 1_000_000_000


def stamp_ns(stamp):
    """Nanoseconds of a ``builtin_interfaces/Time`` (``header.stamp``)."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def set_stamp(stamp, t_ns):
    """Set a ``builtin_interfaces/Time`` (``header.stamp``) to ``t_ns`` [ns]; return it."""
    stamp.sec, stamp.nanosec = divmod(int(t_ns), NS_PER_S)
    return stamp


def seconds_to_ns(seconds):
    """Seconds to whole nanoseconds (rounded)."""
    return round(seconds * NS_PER_S)


def period_ns(rate_hz):
    """Return the tick period [ns] of ``rate_hz`` (rounded to whole nanoseconds)."""
    return round(NS_PER_S / rate_hz)


# --- diagnostics keys -------------------------------------------------------------------

# Values every airloads_node status carries (with more per input mode and model).
RATE_TARGET_KEY = 'rate_hz_target'
RATE_ACHIEVED_KEY = 'rate_hz_achieved'
TICK_SOURCE_KEY = 'tick_source'
# Run-summary keys (diagnostics carry each as ``<key>_total``).
CLOCK_JUMPS_KEY = 'clock_jumps'              # jumps beyond max_catch_up, both ways
INSTANTS_SKIPPED_KEY = 'instants_skipped'    # instants not stepped after them
HARDWARE_ID_KEY = 'hardware_id'
LOGGER_KEY = 'logger'
