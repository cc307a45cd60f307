# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Offline replay of a recorded run: re-run the node's tick on the log.

The node logs, for every step, the inputs it used and the loads it computed
(``airloads``: log time = tick time, header stamp = the instant the loads
belong to), the stamped input messages as received (log time = receive time),
plus its validated configuration, resets and clock jumps as metadata records.
``replay_run`` rebuilds the configuration from the log (``run_config``: the
node's own validation, no defaults of its own) and runs the node's tick,
``stepping.Stepper``, at every logged tick with the samples received before it:
interpolation, extrapolation and its corrections, kinematics, clipping, rate
changes and late steps are re-run, not read back. The model is deterministic, so
the recomputed inputs and loads equal the recorded ones to rounding. A ``topics``
run with one configuration is replayed in one vectorized ``simulate`` per reset.
Topics are found by suffix (a bag recorded under a namespace).
"""

from dataclasses import dataclass, field, replace
import json
import math
from typing import Dict, List, Tuple

from airfoil_ros.bag.columns import COLUMN_TYPES, Columns, scan
from airfoil_ros.bag.reader import read_messages
from airfoil_ros.bag.record import AIRLOADS_FIELDS
from airfoil_ros.bag.rosbag2 import BagError
from airfoil_ros.inputs import InputConfig
from airfoil_ros.model import AirfoilParams, simulate
from airfoil_ros.model.loads import section_wrench
from airfoil_ros.model.stall import simulate_stall, StallParams
from airfoil_ros.nodes.parameters import defaults, input_config
from airfoil_ros.stepping import RunConfig, Stepper
from airfoil_ros.wing import logged_wing, section_fields, wing_wrench
import numpy as np

LOAD_NAMES = ('cn', 'cm', 'cc', 'cd')
INPUT_NAMES = ('alpha', 'q', 'mach')


@dataclass
class Recording:
    """The per-tick record of a run, as arrays, its configuration changes and inputs."""

    stamps_ns: np.ndarray                   # tick times [ns] (log time)
    values: np.ndarray                      # (N, 7): alpha, q, mach, cn, cm, cc, cd
    configs: List[Tuple[int, dict]]         # (from tick ns, airfoil_ros metadata)
    resets: List[int]                       # tick ns at which the model was reset
    jumps: List[int] = field(default_factory=list)   # ticks after a clock jump [ns]
    loads_stamps_ns: np.ndarray = None      # header stamps: tick - input_delay [ns]
    mode: str = 'topics'
    inputs: Dict[str, Columns] = field(default_factory=dict)   # stamped inputs, mach
    topic: str = '/airloads'
    topics: Tuple[str, ...] = ()            # every topic of the bag


def node_parameters(config):
    """Return the node parameter values of an ``airfoil_ros`` metadata record.

    Parameters a log predates take the node's defaults (``parameters.defaults``):
    replay keeps no defaults of its own.
    """
    values = defaults()
    values.update(json.loads(config['node_parameters']))
    return values


def run_config(config, first):
    """Rebuild the RunConfig of an ``airfoil_ros`` metadata record (``first``: the run's first).

    The validated ``input_config`` the node logged, or (older logs) the one its
    parameters give through the node's own ``input_config``.
    """
    logged = config.get('input_config')
    inputs = (InputConfig.from_dict(json.loads(logged)) if logged
              else input_config(node_parameters(config)))
    return RunConfig(airfoil=_airfoil(config), rate_hz=float(config['rate_hz']),
                     initial=config['initial'], inputs=inputs,
                     stall=_stall_params(config if 'stall_params' in config else first),
                     wing=logged_wing(config))


def find_topic(names, name, namespace=None):
    """Return the bag topic ``name`` under ``namespace``, or the one topic ending in ``/name``."""
    if namespace is not None:
        wanted = namespace.rstrip('/') + '/' + name
        return wanted if wanted in names else None
    found = sorted(topic for topic in names if topic == '/' + name
                   or topic.endswith('/' + name))
    if len(found) > 1:
        raise BagError(f'several {name} topics ({", ".join(found)}): choose one with '
                       '--namespace')
    return found[0] if found else None


# The input topics each mode's replay reads (beside airloads).
_INPUT_TOPICS = {'topics': (), 'stamped': ('inputs',), 'joint_states': ('joint_states', 'mach')}


def read_recording(path, namespace=None):
    """Read the per-tick record, the stamped inputs and the airfoil_ros metadata of a bag.

    One pass over the bag: a channel is read when its name ends as the airloads
    topic or an input topic of the run's mode does (by the metadata read before
    it; every mode's while none was), and the topics are chosen among them after.
    """
    found = scan(path, _replay_topics(namespace))
    configs, resets, jumps = [], [], []
    for name, data in found.metadata:
        if name == 'airfoil_ros':
            configs.append((int(data['from_tick_ns']), data))
        elif name == 'airfoil_ros.reset':
            resets.append(int(data['tick_ns']))
        elif name == 'airfoil_ros.clock_jump':
            jumps.append(int(data['tick_ns']))
    if not configs:
        raise BagError(f'{path} has no airfoil_ros metadata record: not written by '
                       'airloads_node')
    names = found.topics
    topic = find_topic(names, 'airloads', namespace)
    if topic is None:
        raise BagError(f'{path} has no airloads topic'
                       + (f' under {namespace}' if namespace else '')
                       + f' (topics: {", ".join(sorted(names))})')
    mode = node_parameters(configs[0][1])['input_mode']
    prefix = topic[:-len('airloads')]
    input_topics = [prefix + name for name in _INPUT_TOPICS[mode] if prefix + name in names]
    columns = found.columns
    if topic not in columns:
        raise BagError(f'{path} has no {topic} messages')
    for name in (topic, *input_topics):
        if found.types[name] not in COLUMN_TYPES:
            raise BagError(f'{name}: {found.types[name]} is not a Float64 or JointState '
                           'topic')
    loads = columns[topic]
    if loads.position.shape[1] < len(AIRLOADS_FIELDS):
        raise BagError(f'{topic}: {loads.position.shape[1]} values a message, expected '
                       f'{len(AIRLOADS_FIELDS)} ({", ".join(AIRLOADS_FIELDS)})')
    inputs = {name[len(prefix):]: columns[name] for name in input_topics if name in columns}
    return Recording(loads.log_ns, loads.position, configs, resets, jumps, loads.stamp_ns,
                     mode, inputs, topic, tuple(sorted(names)))


def _replay_topics(namespace):
    """Return ``columns.scan``'s choice of the channels a replay reads."""
    def select(topic, schema, metadata):
        if schema not in COLUMN_TYPES:
            return False
        base = topic.rsplit('/', 1)[-1]
        if namespace is not None and topic != namespace.rstrip('/') + '/' + base:
            return False
        first = next((data for name, data in metadata if name == 'airfoil_ros'), None)
        wanted = (_INPUT_TOPICS[node_parameters(first)['input_mode']] if first is not None
                  else [name for names in _INPUT_TOPICS.values() for name in names])
        return base == 'airloads' or base in wanted
    return select


def _airfoil(config):
    return AirfoilParams.from_dict(json.loads(config['airfoil_params']))


def replay_run(recording, inputs=None, on_time=False):
    """Re-run every logged tick through ``stepping.Stepper``, as the node ran it.

    ``inputs``: a function of each logged InputConfig returning the one to replay
    with (what-if runs, e.g. another ``extrapolation``); ``on_time``: every sample
    received at its stamp (no underrun: the loads of the samples).

    Returns (inputs, loads): (N, 3) alpha, q, mach and (N, 4) cn, cm, cc, cd per
    logged step, NaN where the replay gave no step; a wing's are (N, 3, sections)
    and (N, 4, sections). Each tick takes the
    configuration changes and resets logged at it and sees the samples received
    before it (their log times); in the stamped modes it steps the instants it
    logged (so ``wait``'s late instants are its own), and extrapolation, the
    corrections of a late sample and the clipping to the limits are re-run.
    ``topics`` mode steps the recorded inputs.
    """
    changes = sorted(recording.configs, key=lambda item: item[0])
    first = changes[0][1]

    def configured(data):
        run = run_config(data, first)
        return run if inputs is None else replace(run, inputs=inputs(run.inputs))

    runs = {tick: configured(data) for tick, data in changes[1:]}
    stepper = Stepper(configured(first))
    ticks = recording.stamps_ns.tolist()
    instants = _instants(recording).tolist()
    recorded = recording.values[:, :3].tolist()
    rows_of = {}
    for row, tick in enumerate(ticks):
        rows_of.setdefault(tick, []).append(row)
    feed = _SampleFeed(recording, stepper.aligned, first)
    if on_time:
        feed.receives = [stamp for stamp, _ in feed.samples]
    sections = () if stepper.run.wing is None else (stepper.run.wing.count,)
    inputs = np.full((len(ticks), 3) + sections, np.nan)
    loads = np.full((len(ticks), 4) + sections, np.nan)
    resets, jumps = set(recording.resets), set(recording.jumps)
    for tick in sorted(set(rows_of) | set(runs) | resets | jumps):
        feed.until(tick)
        run, reset, rows = runs.get(tick), tick in resets, rows_of.get(tick, [])
        jumped = tick in jumps
        if stepper.aligned is None:
            for k, row in enumerate(rows or [None]):
                steps = stepper.tick(tick, run=run if k == 0 else None,
                                     reset=reset and k == 0, jumped=jumped and k == 0,
                                     topic_inputs=None if row is None else recorded[row])
                for step in steps:
                    inputs[row], loads[row] = step.values[:3], step.values[3:7]
            continue
        row_of = {instants[row]: row for row in rows}
        for step in stepper.tick(tick, run=run, reset=reset, jumped=jumped,
                                 instants=[instants[row] for row in rows]):
            row = row_of[step.instant_ns]
            inputs[row], loads[row] = step.values[:3], step.values[3:7]
    return inputs, loads


class _SampleFeed:
    """Push the logged samples (and ``mach`` topic values) into a replay's AlignedInputs."""

    def __init__(self, recording, aligned, config):
        self.aligned = aligned
        if aligned is None:
            self.samples, self.receives, self.mach = [], [], []
            return
        self.samples, self.receives = _samples(recording, node_parameters(config),
                                               aligned.config, aligned.sections)
        mach = recording.inputs.get('mach')
        self.mach = (list(zip(mach.log_ns.tolist(), mach.position[:, 0].tolist()))
                     if mach is not None else [])
        self.next_sample = self.next_mach = 0

    def until(self, tick):
        """Push everything received before ``tick``."""
        if self.aligned is None:
            return
        samples, receives = self.samples, self.receives
        buffer = self.aligned.samples
        while self.next_sample < len(receives) and receives[self.next_sample] < tick:
            stamp, values = samples[self.next_sample]
            buffer.restart_next = True      # as the node restarted after a clock step
            buffer.push(stamp, receives[self.next_sample], values, math.inf)
            self.next_sample += 1
        while self.next_mach < len(self.mach) and self.mach[self.next_mach][0] < tick:
            self.aligned.mach.push(*self.mach[self.next_mach])
            self.next_mach += 1


def _instants(recording):
    """Return the instants the logged steps belong to: header stamps (older logs: ticks)."""
    stamps = recording.loads_stamps_ns
    return recording.stamps_ns if stamps is None else stamps


def _samples(recording, values, config, sections=None):
    """Return the logged stamped samples as (stamp, values tuple) and receive times.

    A wing's (``sections``, a ``wing.SectionInputs``) are its sample arrays.
    """
    if sections is not None:
        columns = recording.inputs.get('inputs' if recording.mode == 'stamped'
                                       else 'joint_states')
        if columns is None:
            raise BagError(f'{recording.topic}: the bag holds no logged {recording.mode} '
                           'inputs')
        velocity = columns.velocity
        rows = [sections.sample(columns.names, columns.position[row],
                                () if velocity is None or np.isnan(velocity[row]).all()
                                else velocity[row]) for row in range(len(columns.log_ns))]
        return list(zip(columns.stamp_ns.tolist(), rows)), columns.log_ns.tolist()
    if recording.mode == 'stamped':
        columns = recording.inputs.get('inputs')
        needed = ('alpha', 'mach') if config.derivative_q else ('alpha', 'mach', 'q')
        picks = [(columns.position, name) for name in needed] if columns else []
    else:
        columns = recording.inputs.get('joint_states')
        joints = [config.pitch_joint] + ([config.plunge_joint] if config.plunge_joint
                                         else [])
        picks = [(array, joint) for joint in joints
                 for array in (columns.position, columns.velocity)] if columns else []
    if columns is None:
        raise BagError(f'{recording.topic}: the bag holds no logged {recording.mode} inputs')
    missing = [name for _, name in picks if name not in columns.names]
    if missing:
        raise BagError(f'logged {recording.mode} inputs lack {missing}')
    table = np.column_stack([array[:, columns.names.index(name)] for array, name in picks])
    if recording.mode == 'joint_states' and not config.plunge_joint:
        table = np.column_stack([table, np.zeros((len(table), 2))])
    rows = [tuple(row) for row in table.tolist()]
    return list(zip(columns.stamp_ns.tolist(), rows)), columns.log_ns.tolist()


def replay_loads(recording, inputs=None):
    """Recompute the loads of a ``topics`` run with one configuration; an (N, 4) array.

    ``inputs`` defaults to the recorded (alpha, q, mach). Each reset-delimited
    segment is one vectorized ``simulate`` (``replay_run`` steps tick by tick).
    """
    ticks, stamps = recording.stamps_ns, _instants(recording)
    values = recording.values[:, :3] if inputs is None else inputs
    data = recording.configs[0][1]
    params = _airfoil(data)
    stall = _stall_params(data)
    starts = sorted({0, *np.searchsorted(ticks, recording.resets).tolist()} - {len(stamps)})
    out = np.empty((len(stamps), 4))
    for begin, end in zip(starts, starts[1:] + [len(stamps)]):
        t = (stamps[begin:end] - stamps[begin]) * 1e-9
        segment = values[begin:end]
        inputs = (t, segment[:, 0], segment[:, 1], segment[:, 2], data['initial'])
        out[begin:end] = np.column_stack(simulate(params, *inputs) if stall is None
                                         else simulate_stall(params, stall, *inputs))
    return out


def _stall_params(data):
    # Older logs have no stall record: attached model.
    values = json.loads(data.get('stall_params', 'null'))
    return None if values is None else StallParams.from_dict(values)


def compare(path, namespace=None):
    """Replay a bag; return (recording, replayed loads, {name: (max, rms) error}).

    In the stamped modes the recomputed inputs are compared too (names alpha,
    q, mach). Non-finite recorded values make their error NaN (a failure).
    """
    recording = read_recording(path, namespace)
    if recording.mode == 'topics' and len(recording.configs) == 1 and not recording.jumps:
        inputs, replayed = recording.values[:, :3], replay_loads(recording)
    else:
        inputs, replayed = replay_run(recording)
    recorded = recording_values(recording)
    errors = {}
    if recording.mode != 'topics':
        for column, name in enumerate(INPUT_NAMES):
            errors[name] = _error(inputs[:, column] - recorded[:, column])
    for column, name in enumerate(LOAD_NAMES):
        errors[name] = _error(replayed[:, column] - recorded[:, 3 + column])
    wrench = _wrench_error(path, recording, replayed)
    if wrench is not None:
        errors['wrench'] = wrench
    return recording, replayed, errors


def recording_values(recording):
    """Return the logged values by field: (N, fields), a wing's (N, fields, sections)."""
    wing = logged_wing(recording.configs[0][1])
    if wing is None:
        return recording.values
    return section_fields(recording.values, wing.count,
                          recording.values.shape[1] // wing.count)


def _wrench_error(path, recording, replayed):
    """Max and rms error [N, N m] of the logged wrench against the replayed loads, or None.

    Each logged ``wrench`` (stamped like its tick's loads) is recomputed with
    ``model.loads.section_wrench`` from the replayed C_N, C_C, C_M, the tick's
    Mach number and the density, span and airfoil in force at that tick.
    """
    topic = recording.topic[:-len('airloads')] + 'wrench'
    if topic not in recording.topics:       # no wrench logged: nothing to read
        return None
    logged = [(message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec,
               message.wrench) for _, _, message in read_messages(path, [topic])]
    # A log cut mid-chunk may keep the wrench of a step whose airloads message was
    # lost (the wrench's log time is its instant, before the tick's): past the last
    # logged step there is nothing to compare it with.
    last = int(recording.loads_stamps_ns[-1]) if len(recording.loads_stamps_ns) else None
    logged = [(stamp, wrench) for stamp, wrench in logged if last is not None and stamp <= last]
    if not logged:
        return None
    row_of = {stamp: row for row, stamp in enumerate(recording.loads_stamps_ns.tolist())}
    try:
        rows = np.array([row_of[stamp] for stamp, _ in logged])
    except KeyError as error:
        raise BagError(f'{topic}: a wrench stamped {error} ns has no airloads tick') from None
    recorded = np.array([(w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z)
                         for _, w in logged])
    changes = sorted(recording.configs, key=lambda item: item[0])
    starts = np.array([start for start, _ in changes])
    active = np.maximum(np.searchsorted(starts, recording.stamps_ns[rows], 'right') - 1, 0)
    cn, cm, cc = (replayed[rows, LOAD_NAMES.index(name)] for name in ('cn', 'cm', 'cc'))
    if logged_wing(changes[0][1]) is not None:
        mach = recording_values(recording)[rows, INPUT_NAMES.index('mach')]
        expected = np.empty_like(recorded)
        for index, (_, data) in enumerate(changes):     # each configuration's wing
            chosen = active == index
            expected[chosen] = wing_wrench(
                logged_wing(data), cn[chosen], cc[chosen], cm[chosen], mach[chosen],
                _airfoil(data).speed_of_sound, node_parameters(data)['density'])[0].T
        return _error(expected - recorded)
    settings = np.array([(node_parameters(data)['density'], node_parameters(data)['span'],
                          _airfoil(data).chord, _airfoil(data).speed_of_sound)
                         for _, data in changes])[active]
    expected = np.column_stack(np.broadcast_arrays(*section_wrench(
        cn, cc, cm, recording.values[rows, INPUT_NAMES.index('mach')], settings[:, 3],
        settings[:, 0], settings[:, 2], settings[:, 1])))
    return _error(expected - recorded)


def nonfinite_values(recording):
    """Count the non-finite values of the recorded ticks and logged inputs."""
    count = int(np.count_nonzero(~np.isfinite(recording.values)))
    for columns in recording.inputs.values():
        count += int(np.count_nonzero(~np.isfinite(columns.position)))
    return count


def _error(difference):
    if not np.all(np.isfinite(difference)):
        return math.nan, math.nan
    return (float(np.max(np.abs(difference))), float(math.sqrt(np.mean(difference ** 2))))
