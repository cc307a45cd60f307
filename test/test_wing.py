# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A wing of N sections without ROS: the section arrays, inputs per section, the wrench."""

import math
from pathlib import Path

import airfoil_ros
from airfoil_ros.bag.joint_state_template import JointStateTemplate
from airfoil_ros.inputs import AlignedInputs, InputConfig, InputError
from airfoil_ros.model import AirfoilParams, Model
from airfoil_ros.model.batch import BatchModel
from airfoil_ros.model.batch_stall import BatchStallModel
from airfoil_ros.model.loads import section_wrench
from airfoil_ros.model.stall import load_stall_params
from airfoil_ros.stepping import RunConfig, Stepper
from airfoil_ros.wing import (
    field_names, flat_values, section_fields, SectionInputs, wing_wrench, WingConfig,
    WingError,
)
import numpy as np
import pytest

MS = 1_000_000
A = 340.3
FIELDS = ('alpha', 'q', 'mach', 'cn', 'cm', 'cc', 'cd')


def parameters(**overrides):
    """Node parameter values of a three-section wing (the ones WingConfig reads)."""
    values = {'sections': ['root', 'mid', 'tip'], 'section_chords': [0.5, 0.4, 0.3],
              'section_spans': [1.0, 1.0, 0.5], 'section_pitch_axes': [0.25, 0.3, 0.4],
              'section_twists': [0.02, 0.0, -0.03], 'section_positions': [0.5, 1.5, 2.25],
              'section_pitch_joints': [], 'section_plunge_joints': [], 'chord': 0.3,
              'span': 0.0, 'pitch_axis': 0.25, 'pitch_joint': 'pitch', 'plunge_joint': ''}
    values.update(overrides)
    return values


def wing(**overrides):
    return WingConfig.from_parameters(parameters(**overrides))


def input_config(mode='joint_states', **overrides):
    values = {'mode': mode, 'delay_ns': 2 * MS, 'clock_tolerance_ns': 50 * MS,
              'underrun_policy': 'hold', 'wait_limit_ns': 500 * MS,
              'interpolation': 'hermite', 'extrapolation_limit_ns': 10 * MS,
              'derivative_q': False, 'pitch_joint': 'pitch', 'plunge_joint': '',
              'pitch_axis': 0.25, 'alpha_offset': 0.0, 'fixed_mach': 0.3,
              'alpha_limit': math.pi, 'q_limit': 1.0}
    values.update(overrides)
    return InputConfig(**values)


# --- the section arrays ---------------------------------------------------------------

def test_empty_arrays_take_the_shared_single_section_values():
    built = WingConfig.from_parameters(parameters(
        section_chords=[], section_spans=[], section_pitch_axes=[], section_twists=[],
        section_positions=[], chord=0.7, span=2.0, pitch_axis=0.4, plunge_joint='h'))
    assert built.chords == (0.7,) * 3
    assert built.spans == (2.0,) * 3
    assert built.pitch_axes == (0.4,) * 3
    assert built.twists == built.positions == (0.0,) * 3
    assert built.pitch_joints == ('pitch',) * 3            # one joint: a rigid wing
    assert built.plunge_joints == ('h',) * 3


def test_no_sections_is_the_single_section_node():
    assert WingConfig.from_parameters(parameters(
        sections=[], section_chords=[], section_spans=[], section_pitch_axes=[],
        section_twists=[], section_positions=[])) is None


@pytest.mark.parametrize('overrides, message', [
    ({'section_chords': [0.5, 0.4]},
     r'section_chords has 2 entries for 3 sections'),
    ({'section_twists': [0.0, math.nan, 0.0]},
     r"section_twists\[1\] = nan \(section 'mid'\): expected a number in \[-3.14159, 3.14159\]"),
    ({'section_chords': [0.5, -0.1, 0.3]},
     r"section_chords\[1\] = -0.1 \(section 'mid'\): expected a number in \[0.001, 100\] \[m\]"),
    ({'sections': ['root', 'mid', 'root']},
     r"sections\[2\] = 'root' repeats sections\[0\]: section names must be unique"),
    ({'sections': ['root', 'mid/2', 'tip']}, r"sections\[1\] = 'mid/2': a section name"),
    ({'section_pitch_joints': ['p1', '', 'p3']},
     r"section_pitch_joints\[1\] = '' \(section 'mid'\): expected a joint name"),
    ({'section_plunge_joints': ['h1', 'h2']},
     r'section_plunge_joints has 2 entries for 3 sections'),
    ({'sections': [], 'section_positions': [1.0]},
     r'section_positions has 1 entries but sections is empty'),
], ids=['length', 'nan', 'negative-chord', 'duplicate', 'slash', 'empty-joint',
        'joint-length', 'arrays-without-sections'])
def test_bad_arrays_are_refused_naming_the_entry(overrides, message):
    values = parameters(**overrides)
    if not values['sections']:
        values.update(section_chords=[], section_spans=[], section_pitch_axes=[],
                      section_twists=[])
    with pytest.raises(WingError, match=message):
        WingConfig.from_parameters(values)


def test_the_logged_form_rebuilds_the_same_wing():
    built = wing(section_pitch_joints=['a', 'b', 'b'], section_plunge_joints=['h', '', ''])
    assert WingConfig.from_dict(built.to_dict()) == built
    with pytest.raises(WingError, match=r"unknown \['extra'\]"):
        WingConfig.from_dict({**built.to_dict(), 'extra': 1})


def test_field_names_and_values_share_one_section_major_layout():
    built = wing()
    names = field_names(built, FIELDS)
    assert names[:8] == ('root/alpha', 'root/q', 'root/mach', 'root/cn', 'root/cm',
                         'root/cc', 'root/cd', 'mid/alpha')
    values = np.arange(21.0).reshape(7, 3)          # (fields, sections)
    flat = flat_values(values)
    assert flat[names.index('tip/cm')] == values[FIELDS.index('cm'), 2]
    np.testing.assert_array_equal(section_fields(flat, 3, 7), values)
    np.testing.assert_array_equal(section_fields(np.stack([flat, 2 * flat]), 3, 7)[1],
                                  2 * values)


# --- the integrated wrench ------------------------------------------------------------

def test_the_wrench_is_the_hand_sum_with_twist_and_lever_arms():
    two = WingConfig(names=('a', 'b'), chords=(0.5, 0.25), spans=(2.0, 1.0),
                     pitch_axes=(0.25, 0.25), twists=(0.0, math.pi / 2),
                     positions=(1.0, -3.0), pitch_joints=('p', 'p'), plunge_joints=('', ''))
    # q = 1/2 1.2 (0.3 340)^2 = 6242.4 Pa; forces q c b: 6242.4 N and 1560.6 N.
    # a: X = 62.424, Z = 3121.2, T_y = -6242.4 * 0.5 * (-0.02) = 62.424 at y = 1;
    # b (nose up 90 deg): its normal force 1560.6 points along -x, T_y = -39.015, y = -3.
    total, sections = wing_wrench(two, cn=[0.5, 1.0], cc=[0.01, 0.0], cm=[-0.02, 0.1],
                                  mach=0.3, speed_of_sound=340.0, density=1.2,
                                  per_section=True)
    expected = (62.424 - 1560.6, 0.0, 3121.2, 1.0 * 3121.2, 62.424 - 39.015,
                -(1.0 * 62.424 + (-3.0) * (-1560.6)))
    np.testing.assert_allclose(total, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(sections.sum(axis=1), total, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(sections[:, 1], (-1560.6, 0.0, 0.0, 0.0, -39.015, -4681.8),
                               rtol=1e-12, atol=1e-9)
    steps, _ = wing_wrench(two, cn=[[0.5, 1.0]] * 3, cc=[[0.01, 0.0]] * 3,
                           cm=[[-0.02, 0.1]] * 3, mach=0.3, speed_of_sound=340.0,
                           density=1.2)
    np.testing.assert_allclose(steps, np.array([total] * 3).T, rtol=1e-14)


def test_untwisted_sections_sum_the_single_section_wrenches():
    built = wing(section_twists=[0.0, 0.0, 0.0])
    cn, cc, cm, mach = [0.4, 0.5, 0.3], [0.01, 0.02, 0.0], [-0.01, 0.0, 0.02], [0.3, 0.3, 0.4]
    total, _ = wing_wrench(built, cn, cc, cm, mach, A, 1.225)
    single = np.array([section_wrench(cn[i], cc[i], cm[i], mach[i], A, 1.225,
                                      built.chords[i], built.spans[i]) for i in range(3)])
    y = np.array(built.positions)
    hand = single.sum(axis=0)
    hand[3] += (y * single[:, 2]).sum()             # r x F with r = (0, y, 0)
    hand[5] -= (y * single[:, 0]).sum()
    np.testing.assert_allclose(total, hand, rtol=1e-13)


# --- inputs per section ---------------------------------------------------------------

def joint_message(theta, theta_dot, names=('pitch',), extra=()):
    """(names, positions, velocities) of a joint_states message with one pitch joint."""
    return (list(names) + [n for n, _, _ in extra], [theta] * len(names)
            + [p for _, p, _ in extra], [theta_dot] * len(names) + [v for _, _, v in extra])


def test_a_rigid_twisted_wing_equals_one_aligned_section_each():
    """One pitch joint for every section: each section is the single-section input path."""
    built = wing(section_plunge_joints=['h', 'h', 'h'])
    config = input_config(plunge_joint='h', alpha_offset=0.01)
    sections = SectionInputs(built, A, config)
    motion = [(0.05, 1.5, 0.002, -0.04), (0.0515, 1.4, 0.0016, -0.05)]   # theta, rate, h, rate
    samples = [sections.sample(['h', 'pitch'], [h, theta], [h_dot, theta_dot])
               for theta, theta_dot, h, h_dot in motion]
    got = sections.between(samples[0], samples[1], 0.4, 1e-3, 0.3)
    for index in range(built.count):
        single = AlignedInputs(
            input_config(plunge_joint='h', pitch_axis=built.pitch_axes[index],
                         alpha_offset=0.01 + built.twists[index]),
            AirfoilParams(chord=built.chords[index], speed_of_sound=A))
        for k, values in enumerate(motion):
            single.samples.push(k * MS, k * MS, values, 50 * MS)
        alpha, q, mach, _, _, rates = single.inputs_at(int(0.4 * MS), 2 * MS)
        assert got[0][index] == pytest.approx(alpha, rel=1e-14, abs=1e-15)
        assert got[1][index] == pytest.approx(q, rel=1e-14, abs=1e-15)
        assert got[2] == mach
        assert got[3][0][index] == pytest.approx(rates[0], rel=1e-13)
        assert got[3][1][index] == pytest.approx(rates[1], rel=1e-13)


def test_twist_adds_to_each_section_pitch():
    built = wing()
    sections = SectionInputs(built, A, input_config(alpha_offset=0.01))
    sample = sections.sample(*joint_message(0.1, 0.0))
    alpha, q, mach, rates = sections.held(sample, 0.3)
    np.testing.assert_allclose(alpha, 0.1 + 0.01 + np.array(built.twists), rtol=1e-15)
    np.testing.assert_array_equal(q, 0.0)
    assert rates is None


def test_separate_joints_give_each_section_its_own_motion():
    built = wing(section_pitch_joints=['p0', 'p1', 'p2'], section_plunge_joints=['', 'h', ''])
    sections = SectionInputs(built, A, input_config())
    sample = sections.sample(['p2', 'h', 'p0', 'p1'], [0.3, 0.02, 0.1, 0.2],
                             [3.0, 0.5, 1.0, 2.0])
    np.testing.assert_array_equal(sample, [[0.1, 0.2, 0.3], [1.0, 2.0, 3.0],
                                           [0.0, 0.02, 0.0], [0.0, 0.5, 0.0]])


@pytest.mark.parametrize('message, error', [
    ((['pitch', 'x'], [0.1, 0.2], []), None),
    ((['x'], [0.1], [0.0]), r"joint_states lack 'pitch' \(the pitch joint of section 'root'\)"),
    ((['pitch', 'pitch'], [0.1, 0.1], []), r"names repeat 'pitch'"),
    ((['pitch'], [math.nan], []), r"pitch position of section 'root' = nan: not finite"),
    ((['pitch'], [0.1], [math.inf]), r"pitch velocity of section 'root' = inf: not finite"),
    ((['pitch'], [0.1, 0.2], []), r'1 names but 2 positions'),
    ((['pitch'], [4.0], []), r"alpha of section 'root' = 4.02: \|alpha\| > alpha_limit"),
], ids=['ok-no-velocity', 'unknown-joint', 'repeated', 'nan', 'inf-rate', 'lengths',
        'alpha-limit'])
def test_bad_joint_messages_are_refused_naming_the_joint_and_section(message, error):
    sections = SectionInputs(wing(), A, input_config())
    if error is None:
        sample = sections.sample(*message, mach=0.3)
        assert np.isnan(sample[1]).all() and np.isnan(sample[3]).all()   # rates from slopes
        return
    with pytest.raises(InputError, match=error):
        sections.sample(*message, mach=0.3)


def test_a_decoded_message_keeps_its_picks():
    """Names as the decoder gives them (a tuple) are parsed once, not at every sample."""
    sections = SectionInputs(wing(), A, input_config())
    sections.sample(('pitch', 'x'), (0.1, 0.2), (1.0, 0.0))
    picks = sections._picks
    again = sections.sample(('pitch', 'x'), (0.2, 0.3), (1.5, 0.0))
    assert sections._picks is picks
    assert again == (0.2, 1.5, 0.0, 0.0)


def test_a_rigid_wing_within_its_limit_but_not_its_bound_is_not_refused():
    """The rigid wing's bound (max |twist| + |theta|) exceeds the limit; no section does."""
    built = wing()                                     # twists 0.02, 0, -0.03
    sections = SectionInputs(built, A, input_config(alpha_limit=0.125))
    sample = sections.sample(('pitch',), (0.1,), (0.0,), mach=0.3)   # alpha 0.12 at most
    alpha, q, _, _ = sections.held(sample, 0.3)
    np.testing.assert_allclose(alpha, [0.12, 0.1, 0.07], rtol=1e-15)
    assert not sections.clip(alpha, q)[2]
    with pytest.raises(InputError, match=r"alpha of section 'root' = 0.13"):
        sections.sample(('pitch',), (0.11,), (0.0,), mach=0.3)


def stamped_message(built, alpha, mach, q, drop=()):
    names, positions = [], []
    for index, section in enumerate(built.names):
        for field, value in (('alpha', alpha[index]), ('mach', mach[index]),
                             ('q', q[index])):
            if f'{section}/{field}' not in drop:
                names.append(f'{section}/{field}')
                positions.append(value)
    return names[::-1], positions[::-1], []                  # any order


def test_stamped_names_are_section_slash_input():
    built = wing()
    sections = SectionInputs(built, A, input_config('stamped'), mach_range=(0.05, 0.95))
    sample = sections.sample(*stamped_message(built, [0.1, 0.2, 0.3], [0.3, 0.4, 0.5],
                                              [0.01, 0.02, 0.03]))
    np.testing.assert_array_equal(sample, [[0.1, 0.2, 0.3], [0.3, 0.4, 0.5],
                                           [0.01, 0.02, 0.03]])
    with pytest.raises(InputError, match=r"inputs lack 1 names: 'mid/q'"):
        sections.sample(*stamped_message(built, [0.1] * 3, [0.3] * 3, [0.0] * 3,
                                         drop=('mid/q',)))
    with pytest.raises(InputError, match=r"mach of section 'tip' = 0.99: outside"):
        sections.sample(*stamped_message(built, [0.1] * 3, [0.3, 0.3, 0.99], [0.0] * 3))
    derivative = SectionInputs(built, A, input_config('stamped', derivative_q=True))
    sample = derivative.sample(*stamped_message(built, [0.1] * 3, [0.3] * 3, [0.0] * 3,
                                                drop=('root/q', 'mid/q', 'tip/q')))
    assert np.isnan(sample[2]).all()


def test_clip_counts_any_section_beyond_a_limit():
    sections = SectionInputs(wing(), A, input_config(alpha_limit=0.2, q_limit=0.1))
    alpha, q, clipped = sections.clip(np.array([0.1, 0.3, -0.25]), np.array([0.0, 0.0, 0.2]))
    np.testing.assert_array_equal(alpha, [0.1, 0.2, -0.2])
    np.testing.assert_array_equal(q, [0.0, 0.0, 0.1])
    assert clipped
    assert not sections.clip(np.array([0.1]), np.array([0.05]))[2]


# --- the model over the wing and the message ------------------------------------------

def test_batch_wing_wrench_equals_the_sum_of_single_section_models():
    """A pitching rigid twisted wing: BatchModel + wing_wrench = N Models, summed by hand."""
    built = wing()
    config = input_config()
    sections = SectionInputs(built, A, config)
    batch = BatchModel(AirfoilParams(speed_of_sound=A), 1e-3, chords=built.chords,
                       pitch_axes=built.pitch_axes)
    models = [Model(AirfoilParams(chord=c, speed_of_sound=A), 1e-3) for c in built.chords]
    for step in range(200):
        t = step * 1e-3
        theta, theta_dot = 0.05 * math.sin(30.0 * t), 1.5 * math.cos(30.0 * t)
        alpha, q, mach, _ = sections.held(sections.sample(*joint_message(theta, theta_dot)),
                                          0.3)
        loads = batch.step(alpha, q, mach)
        total, _ = wing_wrench(built, loads.cn, loads.cc, loads.cm, mach, A, 1.2)
        hand = np.zeros(6)
        for index, model in enumerate(models):
            speed = 0.3 * A
            axis = built.pitch_axes[index] - 0.25
            chord = built.chords[index]
            single = model.step(theta + built.twists[index] - axis * chord * theta_dot / speed,
                                theta_dot * chord / speed, 0.3)
            wrench = section_wrench(single.cn, single.cc, single.cm, 0.3, A, 1.2, chord,
                                    built.spans[index])
            tau, y = built.twists[index], built.positions[index]
            fx = wrench.force_x * math.cos(tau) - wrench.force_z * math.sin(tau)
            fz = wrench.force_x * math.sin(tau) + wrench.force_z * math.cos(tau)
            hand += (fx, 0.0, fz, y * fz, wrench.torque_y, -y * fx)
        np.testing.assert_allclose(total, hand, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize('count', (1, 3, 200), ids=str)
def test_the_message_bytes_decode_as_the_joint_state(count):
    from rclpy.serialization import deserialize_message
    from rosbags.typesys import get_typestore, Stores
    from sensor_msgs.msg import JointState
    names = [f's{i:03d}/{field}' for i in range(count) for field in FIELDS]
    values = np.random.default_rng(count).normal(size=len(names))
    data = JointStateTemplate(names, 'airfoil')(1_234_567_890_123, values)
    message = deserialize_message(data, JointState)
    assert list(message.name) == names
    np.testing.assert_array_equal(message.position, values)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (1234, 567_890_123)
    assert message.header.frame_id == 'airfoil'
    store = get_typestore(Stores.ROS2_JAZZY)
    decoded = store.deserialize_cdr(data, 'sensor_msgs/msg/JointState')
    np.testing.assert_array_equal(decoded.position, values)
    assert len(decoded.velocity) == len(decoded.effort) == 0


def test_a_stalled_rigid_wing_steps_each_section_as_the_single_section_stall_node():
    """stall_table with sections: the Stepper's wing = one stalled single-section Stepper each.

    A rigid twisted wing pitching 12 +- 10 deg through ``joint_states`` (the shipped NACA
    0012 table at M 0.3): every field, f'' and C_N^v too, of every section equals the
    single-section Stepper of that section (its chord, pitch axis, twist as alpha_offset)
    on the same samples at the same ticks.
    """
    table = Path(airfoil_ros.__file__).parents[1] / 'config/airfoils/naca0012.yaml'
    stall = load_stall_params(table)
    built = wing()
    config = input_config(underrun_policy='hold')
    wing_run = RunConfig(AirfoilParams(speed_of_sound=A), 1000.0, 'steady', config, stall,
                         built)
    stepper = Stepper(wing_run)
    assert isinstance(stepper.model, BatchStallModel)
    singles = [Stepper(RunConfig(
        AirfoilParams(chord=built.chords[index], speed_of_sound=A), 1000.0, 'steady',
        input_config(underrun_policy='hold', pitch_axis=built.pitch_axes[index],
                     alpha_offset=built.twists[index]), stall)) for index in range(built.count)]
    compared = 0
    for k in range(400):
        t = k * 1e-3
        theta = math.radians(12.0) + math.radians(10.0) * math.sin(2.0 * math.pi * 4.0 * t)
        theta_dot = math.radians(10.0) * 2.0 * math.pi * 4.0 * math.cos(2.0 * math.pi * 4.0 * t)
        sample = stepper.aligned.sections.sample(['pitch'], [theta], [theta_dot], 0.3)
        stepper.aligned.samples.push(k * MS, k * MS, sample, 50 * MS)
        for single in singles:
            single.aligned.samples.push(k * MS, k * MS, (theta, theta_dot, 0.0, 0.0), 50 * MS)
        steps = stepper.tick(k * MS + 3 * MS)
        for index, single in enumerate(singles):
            alone = single.tick(k * MS + 3 * MS)
            assert [s.instant_ns for s in alone] == [s.instant_ns for s in steps]
            for step, want in zip(steps, alone):
                assert step.values.shape == (len(FIELDS) + 2, built.count)
                np.testing.assert_allclose(step.values[:, index], want.values, rtol=1e-12,
                                           atol=1e-13)
                compared += 1
    assert compared >= 300 * built.count
    assert stepper.model.onsets >= built.count        # every section stalled
