# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airloads node's outputs with ``sections``: one message for all, the wrench summed.

Per step (a ``stepping.Step`` whose values are (fields, N) arrays):

- ``airloads``: ``sensor_msgs/JointState`` named ``<section>/<field>`` (section-major,
  ``wing.field_names``), built as CDR bytes by ``bag.joint_state_template`` (rclpy
  would convert every name at every publish) and published and logged as those
  bytes;
- ``wrench``: ``geometry_msgs/WrenchStamped``, the sum over sections about the
  frame origin (``wing.wing_wrench``), with ``density`` set and a span > 0,
  published and logged as CDR bytes too (``publish_wrench``: rclpy's conversion
  of a message costs more than the sum);
- ``section_wrenches`` (``section_wrenches`` parameter): ``JointState`` named
  ``<section>/force_x`` .. ``<section>/torque_z``, each section's share of it.
"""

from airfoil_ros.bag.joint_state_template import JointStateTemplate
from airfoil_ros.bag.record import wrench_message
from airfoil_ros.bag.rosbag2 import TemplateSerializer
from airfoil_ros.interface import AIRLOADS_FRAME
from airfoil_ros.wing import coefficient_wrench, field_names, flat_values, WRENCH_FIELDS
import numpy as np
from sensor_msgs.msg import JointState

SECTION_WRENCHES_TOPIC = 'section_wrenches'


class WingOutputs:
    """Messages of a wing's steps (see the module docstring).

    Parameters
    ----------
    node : AirloadsNode
        Supplies ``config`` (its ``wing``, ``density``, airfoil) at each step.
    fields : tuple of str
        The fields of a section (``AIRLOADS_FIELDS``).
    qos : QoSProfile
        Of the outputs.
    wrench_publisher : rclpy Publisher, optional
        The node's ``wrench`` publisher (``publish_wrench``).
    """

    def __init__(self, node, fields, qos, wrench_publisher=None):
        self._node = node
        wing = node.config.wing
        self.fields = fields
        self.names = field_names(wing, fields)
        self._airloads = JointStateTemplate(self.names, AIRLOADS_FRAME)
        # the message's positions, section-major: a step's (fields, N) values go in as
        # their transpose, one pass
        self._by_section = self._airloads.positions.reshape(wing.count, len(fields))
        # the rows C_N, C_M, C_C of a step's values (adjacent in AIRLOADS_FIELDS)
        self._mach_row = fields.index('mach')
        self._loads_rows = slice(fields.index('cn'), fields.index('cn') + 3)
        if tuple(fields[self._loads_rows]) != ('cn', 'cm', 'cc'):
            raise ValueError(f'fields {fields}: expected cn, cm, cc in a row')
        self._wrench_publisher = wrench_publisher
        self._wrench_cdr = TemplateSerializer(wrench_message(), _assign_wrench, 6, stamped=True)
        self._sections_publisher = self._section_wrenches = None
        if node.parameters.value('section_wrenches'):
            self._section_wrenches = JointStateTemplate(field_names(wing, WRENCH_FIELDS),
                                                        AIRLOADS_FRAME)
            self._sections_publisher = node.create_publisher(
                JointState, SECTION_WRENCHES_TOPIC, qos)
        self._log = None

    @property
    def message_bytes(self):
        """Bytes of one ``airloads`` message."""
        return self._airloads.size

    def add_log_topics(self, topics, airloads_topic, qos):
        """Make ``topics`` (BagWriter topics) log the wing's messages as their bytes."""
        topics[airloads_topic] = (JointState, qos, None)
        if self._sections_publisher is not None:
            topics[self._sections_publisher.topic_name] = (JointState, qos, None)

    def log_to(self, writer):
        """Log the section wrenches to ``writer`` (the node logs ``airloads``)."""
        self._log = writer

    def airloads(self, step):
        """Return the CDR bytes of the step's ``airloads`` message."""
        np.copyto(self._by_section, step.values.T)
        return self._airloads(step.instant_ns)

    def _beyond(self, alpha, limit):
        """Return (section name, alpha) of the largest |alpha| when it exceeds ``limit``."""
        if -limit <= alpha.min() and alpha.max() <= limit:
            return None                     # the usual case: two reductions
        index = int(np.abs(alpha).argmax())
        return self._node.config.wing.names[index], float(alpha[index])

    def alpha_warning(self, alpha):
        """Return (key, message function) of the sections' alpha out of the model, or None.

        The attached model: the largest |alpha| beyond ``alpha_attached_max``; the
        stall model (``stall_table``): the first alpha beyond the table's range,
        whose end values are held. The node counts it as ``alpha_beyond_attached``
        and logs it rate-limited by the key, as for a single section.
        """
        config = self._node.config
        names = config.wing.names
        if config.stall is None:
            beyond = self._beyond(alpha, config.alpha_attached_max)
            if beyond is None:
                return None
            return 'alpha_beyond_attached', lambda: (
                f'|alpha| = {abs(beyond[1]):.4f} rad of section {beyond[0]!r} exceeds '
                f'alpha_attached_max = {config.alpha_attached_max:.4f} rad: attached-flow '
                'model, no stall')
        low, high = config.stall.table.alpha_range
        outside = (alpha < low) | (alpha > high)
        if not outside.any():
            return None
        index = int(np.argmax(outside))
        return 'alpha_beyond_table', lambda: (
            f'alpha = {alpha[index]:.4f} rad of section {names[index]!r} is beyond the table '
            f'[{low:.4f}, {high:.4f}] rad: its end values are held')

    def publish_wrench(self, step):
        """Publish and log the step's integrated wrench as CDR bytes (and the sections').

        The bytes are those the log's serializer writes (``bag.record.log_topics``).
        """
        data = self._wrench_cdr(self.wrench(step), step.instant_ns)
        self._wrench_publisher.publish(data)
        if self._log is not None:
            self._log.put(self._wrench_publisher.topic_name, step.instant_ns, data)

    def wrench(self, step):
        """Return the integrated wrench (six floats) of a step; publish and log the sections'."""
        config = self._node.config
        values = step.values
        mach = values[self._mach_row]
        if config.inputs.mode == 'joint_states':   # one Mach for all (``SectionInputs``)
            mach = float(mach[0])
        total, sections = coefficient_wrench(
            config.wing, values[self._loads_rows], mach,
            config.airfoil.speed_of_sound, config.density,
            per_section=self._sections_publisher is not None)
        if self._sections_publisher is not None:
            data = self._section_wrenches(step.instant_ns, flat_values(sections))
            self._sections_publisher.publish(data)
            if self._log is not None:
                self._log.put(self._sections_publisher.topic_name, step.instant_ns, data)
        # six floats: the message's fields take them as they are and the log pickles
        # a tuple of floats several times faster than an ndarray
        return tuple(total.tolist())


def _assign_wrench(message, values):
    """Put the six floats (force x, y, z, torque x, y, z) into a WrenchStamped."""
    wrench = message.wrench
    (wrench.force.x, wrench.force.y, wrench.force.z,
     wrench.torque.x, wrench.torque.y, wrench.torque.z) = values
