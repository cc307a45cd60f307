# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Live loads against the offline solution, input mode by input mode (``bench --node --fidelity``).

Each case runs motion_node and airloads_node (``bench.node.run_node``) with the node
logging to MCAP, and a bare 1 kHz loop beside them (the machine's floor); the live
loads are compared at their stamps with the converged solution of the commanded
motion, with and without the instants near inputs that came later than the delay.
"""

import math
import os
import tempfile
import time

from airfoil_ros.tools.bench.machine import finish_bare_loop, start_bare_loop
from airfoil_ros.tools.bench.node import run_node
import numpy as np

# Fidelity cases: label -> (motion_node output, airloads_node arguments). The node's
# defaults in the stamped modes: input_delay 2 ms, underrun_policy extrapolate,
# interpolation hermite (with the model's cubic hold).
_HOLD = ['-p', 'underrun_policy:=hold', '-p', 'interpolation:=linear']
_WAIT = ['-p', 'underrun_policy:=wait']
FIDELITY_MODES = {
    'topics': ('topics', ['-p', 'input_mode:=topics']),
    'topics q=derivative': ('topics', ['-p', 'input_mode:=topics',
                                       '-p', 'q_source:=derivative']),
    'stamped delay 0 hold': ('stamped', ['-p', 'input_mode:=stamped', '-p', 'input_delay:=0.0',
                                         *_HOLD]),
    'stamped 2ms hold': ('stamped', ['-p', 'input_mode:=stamped', *_HOLD]),
    'joint_states 2ms hold': ('joint_states', ['-p', 'input_mode:=joint_states', *_HOLD]),
    'stamped 2ms wait': ('stamped', ['-p', 'input_mode:=stamped', *_WAIT]),
    'joint_states 2ms wait': ('joint_states', ['-p', 'input_mode:=joint_states', *_WAIT]),
    'stamped defaults': ('stamped', ['-p', 'input_mode:=stamped']),
    'joint_states defaults': ('joint_states', ['-p', 'input_mode:=joint_states']),
}
FIDELITY_HEADER = (
    f"  {'case':27s} {'node':>5s} {'motion':>6s} | {'C_N rms':>15s} {'C_N max':>15s} | "
    f"{'C_M rms':>15s} {'C_M max':>15s} | {'underruns':>9s} {'outside':>7s} {'stalls':>6s} "
    f"{'lost':>4s} "
    f"{'late w/m':>8s} {'wait ms':>7s} {'age ms':>6s} {'missed':>6s} {'floor':>5s} "
    f"{'gap ms':>6s} | "
    f"{'extrap':>6s} {'beyond':>6s} {'corr':>5s} {'p99.9 ms':>8s} {'> delay':>7s} | "
    f"{'outside stalls: C_N rms, max, C_M rms, max':>44s} | "
    f"{'within limit: C_N rms, max, C_M rms, max':>40s}\n"
    '  (errors as % of amplitude against the converged solution of the commanded motion '
    "at the loads' stamps: live / offline = simulate at the node's instants on exact "
    'samples; underruns: instants no received sample reached when due (as the node counts '
    'them); outside: instants whose sample came later than the delay, from the log, with no '
    "stall longer than the delay of a bare 1 kHz loop run beside (the machine's floor) "
    "within the delay of the instant; stalls: the floor's stalls longer than the delay (1 "
    'ms with no delay); lost: samples sent but not received (gaps in the received stamps); '
    'late w/m: instants published later than input_delay after their stamp (from the log: '
    'tick time - stamp), w: stepped after a tick that ran without them (waiting for their '
    'samples), m: their own tick was missed (the tick thread woke periods late: stepped at '
    'the next tick, on time for their inputs); wait: with underrun_policy wait, the longest '
    'wait; missed: ticks the node missed; floor: ticks a bare loop at the node rate missed '
    'in the same span (the machine alone); gap: the longest time between two received '
    'input samples, a stall of the sender, the transport or the VM; outside stalls: live '
    'errors without the loads near samples that arrived later than the delay after their '
    'stamp (topics: input gaps longer than two sample periods), up to 0.1 s after their '
    'arrival, and the share of loads kept; extrap, beyond, corr: with underrun_policy '
    'extrapolate, the instants stepped on extrapolated inputs, those further than '
    'extrapolation_limit past the newest sample (held), the corrections; p99.9, > delay: '
    "the samples' latency (receive - stamp) p99.9 and the share later than input_delay; "
    'within limit: live errors without the instants further than extrapolation_limit past '
    'the newest sample received before their tick (held), the share of loads kept, and the '
    "held instants that no floor stall explains (as for outside, with the limit's reach))")


def fidelity_case(mode, node_rate, motion_rate, duration_s, extra_args=()):
    """Run one fidelity case; return (live errors, offline errors, node figures)."""
    from airfoil_ros.bag.columns import read_columns
    from airfoil_ros.model import AirfoilParams
    from airfoil_ros.tools import fidelity
    from airfoil_ros.tools.processes import config_file
    output, node_args = FIDELITY_MODES[mode]
    warmup_s = 3.0
    origin_ns = time.time_ns() + int(warmup_s * 1e9)
    motion_file = config_file('demo_motion.yaml')
    delay_ns = _seconds_ns([*node_args, *extra_args], 'input_delay')   # --set ... wins
    limit_ns = _seconds_ns([*node_args, *extra_args], 'extrapolation_limit')
    # The machine's floor in the same run: a bare 1 kHz loop, its stalls longer than
    # the delay (1 ms with no delay), from before the warm-up to after the case.
    floor = start_bare_loop(node_rate, warmup_s + duration_s + 8.0, max(delay_ns, 1_000_000))
    # The node's own log holds every tick (a listener may drop messages under load).
    with tempfile.TemporaryDirectory() as folder:
        log = os.path.join(folder, 'fidelity.mcap')
        values = run_node(node_rate, duration_s,
                          [*node_args, *extra_args, '-p', f'mcap_path:={log}'],
                          warmup_s=warmup_s, input_rate_hz=motion_rate,
                          motion_args=['--params-file', str(motion_file),
                                       '-p', f'output:={output}',
                                       '-p', f'time_origin_ns:={origin_ns}',
                                       # the sender's sample thread at the node's priority
                                       *[argument for argument in extra_args
                                         if argument.startswith('realtime_priority:=')
                                         for argument in ('-p', argument)]])
        input_topic = {'topics': '/alpha', 'stamped': '/inputs',
                       'joint_states': '/joint_states'}[output]
        columns = read_columns(log, ['/airloads', input_topic])
        loads = columns['/airloads']
    floor = finish_bare_loop(floor)
    stalls = np.array(floor['stalls'], dtype=np.int64).reshape(-1, 2)
    # From 0.5 s past the motion's start to the moment the processes are told to stop.
    # and 0.5 s past the node's first load (its own start-up transient, when
    # discovery took longer than the warm-up).
    begin = max(origin_ns, int(loads.stamp_ns[0])) + 500_000_000
    keep = (loads.stamp_ns >= begin) & (loads.log_ns < values['stopped_ns'])
    stamps, live = loads.stamp_ns[keep], loads.position[keep, 3:7]
    if stamps.size < 100:
        raise RuntimeError(f'{mode}: only {stamps.size} loads received')
    motion = fidelity.motion_values(motion_file, output=output, time_origin_ns=origin_ns,
                                    rate_hz=motion_rate)
    params = AirfoilParams()
    reference = fidelity.reference_loads(params, motion, stamps)
    offline = fidelity.offline_loads(params, motion, stamps)
    # Stalls of the sender, the transport or the VM: gaps between received samples.
    received = columns[input_topic].log_ns
    received = received[received >= stamps[0]]
    gaps = np.diff(received)
    values['input_gap_max_ms'] = float(np.max(gaps)) * 1e-6
    # The exception: leave out the loads near inputs that came too late to be
    # used (later than the delay after their stamp; topics: gaps of more than two
    # sample periods), from the sample's instant to 0.1 s after its arrival.
    inputs = columns[input_topic]
    values['floor_stalls'] = int(np.count_nonzero(
        (stalls[:, 1] > stamps[0]) & (stalls[:, 0] < values['stopped_ns'])))
    if inputs.stamp_ns is not None:
        sent = inputs.stamp_ns
        # Samples the sender published but the node never received (history overflow).
        compared = sent[(sent >= stamps[0]) & (sent <= stamps[-1])]
        period = float(np.median(np.diff(compared)))
        if abs(period * motion_rate * 1e-9 - 1.0) > 0.01:
            raise RuntimeError(f'{mode}: motion_node sampled every {period * 1e-6:.3f} ms, '
                               f'not at the {motion_rate:g} Hz asked for')
        values['samples_lost'] = int(np.sum(np.round(np.diff(compared) * motion_rate * 1e-9)
                                            - 1))
        late = inputs.log_ns - sent > delay_ns
        spans = zip(sent[late] - delay_ns, inputs.log_ns[late])
        values['underruns_outside'] = underruns_outside_stalls(stamps, sent, inputs.log_ns,
                                                               delay_ns, stalls)
        # The other exception: instants further than extrapolation_limit past
        # the newest sample received before their tick (held: no method knows them).
        within = ~fidelity.beyond_limit(loads, inputs, limit_ns)[keep]
        values['held_outside'] = underruns_outside_stalls(stamps, sent, inputs.log_ns,
                                                          delay_ns, stalls, limit_ns)
        values['within_share'] = float(np.mean(within))
        values['within'] = fidelity.errors_percent(live[within], reference[within])
    else:
        stalls = np.flatnonzero(gaps > round(2e9 / motion_rate))
        spans = zip(received[stalls], received[stalls + 1])
    outside = np.ones(stamps.size, dtype=bool)
    for begin, end in spans:
        outside[np.searchsorted(stamps, begin):np.searchsorted(stamps, end + 100_000_000)] = (
            False)
    values['outside_share'] = float(np.mean(outside))
    values['outside'] = (fidelity.errors_percent(live[outside], reference[outside])
                         if np.count_nonzero(outside) > 1 else
                         dict.fromkeys(fidelity.LOADS, (math.nan, math.nan)))
    # Missed ticks of the compared span, from the gaps between the logged ticks.
    # (wait: several steps of one tick share its log time).
    values['published_late'] = late_instants(loads.log_ns, loads.stamp_ns, keep, delay_ns) if (
        inputs.stamp_ns is not None) else 'n/a'
    ticks = np.unique(loads.log_ns[keep])
    values['missed_compared'] = int(np.sum(np.diff(ticks) // round(1e9 / node_rate) - 1))
    misses = np.array(floor['misses'], dtype=np.int64).reshape(-1, 2)
    values['floor_missed'] = int(misses[(misses[:, 0] > ticks[0]) & (misses[:, 0] <= ticks[-1]),
                                        1].sum())
    return (fidelity.errors_percent(live, reference), fidelity.errors_percent(
        offline, reference), values)


def late_instants(log_ns, stamp_ns, keep, delay_ns):
    """Return 'w/m': the kept loads logged later than ``delay_ns`` after their stamp.

    ``w``: a logged tick came between their own tick (stamp + delay) and theirs
    (they waited for their samples); ``m``: none did (their own tick was missed:
    the thread woke periods late and stepped them at its next tick). A tick is
    logged (at its time on the tick grid) when it steps: every tick with
    ``extrapolate`` and ``hold``; with ``wait`` a tick that stepped nothing leaves
    no record, so its waiting instants count in ``m`` (the node's own count of
    waited instants is the ``wait`` policy's diagnostics).
    """
    ticks = np.unique(log_ns)
    late = keep & (log_ns - stamp_ns > delay_ns)
    previous = ticks[np.searchsorted(ticks, log_ns[late]) - 1]
    waited = int(np.count_nonzero(previous >= stamp_ns[late] + delay_ns))
    return f'{waited}/{int(np.count_nonzero(late)) - waited}'


def underruns_outside_stalls(instants, sample_stamps, receives, delay_ns, stalls, reach_ns=0):
    """Count the instants whose samples came late where the floor shows no stall > the delay.

    An instant underruns when no sample stamped at or after it was received by
    the time it is due, ``instant + delay`` (samples arrive in stamp order); a
    floor stall ([due, woken] wall-clock times [ns], each longer than the delay)
    explains it when it overlaps [instant - delay, instant + delay], the span in
    which the missing sample should have been sent and received. With
    ``reach_ns`` (extrapolation_limit): the instants no sample stamped after
    ``instant - reach`` reached (held), and spans from ``instant - reach - delay``.
    """
    known = np.searchsorted(receives, instants + delay_ns, side='left') - 1
    newest = np.where(known >= 0, sample_stamps[known.clip(0)], np.iinfo(np.int64).min)
    underran = newest < instants - reach_ns
    begin, end = instants[underran] - reach_ns - delay_ns, instants[underran] + delay_ns
    if not stalls.size:
        return int(begin.size)
    order = np.argsort(stalls[:, 0])
    starts, latest_end = stalls[order, 0], np.maximum.accumulate(stalls[order, 1])
    # Of the stalls starting before the span's end, does one end after its start?
    last = np.searchsorted(starts, end, side='left')
    explained = (last > 0) & (latest_end[(last - 1).clip(0)] > begin)
    return int(np.count_nonzero(~explained))


def correction_cost_us(instants=20, repeats=200):
    """Time a correction of ``instants`` extrapolated instants (``stepping.Stepper``).

    A 1 kHz joint_states stream (Hermite, extrapolate, 2 ms delay) stalls for
    ``instants`` ticks, then its samples arrive: the tick that takes them re-steps
    the instants from the checkpoint and steps its own. Returns (median, p99) of that
    tick's CPU time minus an ordinary tick's median [us].
    """
    from airfoil_ros.inputs import InputConfig
    from airfoil_ros.model import AirfoilParams
    from airfoil_ros.stepping import RunConfig, Stepper
    ms = 1_000_000
    config = InputConfig(
        mode='joint_states', delay_ns=2 * ms, clock_tolerance_ns=50 * ms,
        underrun_policy='extrapolate', wait_limit_ns=500 * ms, interpolation='hermite',
        extrapolation_limit_ns=10 * ms, derivative_q=False, pitch_joint='pitch',
        plunge_joint='', pitch_axis=0.25, alpha_offset=0.0, fixed_mach=0.4,
        alpha_limit=math.pi, q_limit=1.0)
    run = RunConfig(airfoil=AirfoilParams(), rate_hz=1000.0, initial='steady',
                    inputs=config, stall=None)
    corrections, ordinary = [], []
    for _ in range(repeats):
        stepper = Stepper(run)
        samples = stepper.aligned.samples
        for k in range(1, 50 + instants + 2):
            tick = k * ms
            late = 40 <= k < 40 + instants          # samples 40 .. held back
            if not late:
                for i in range(max(0, k - 1 - (instants if k == 40 + instants else 0)), k):
                    t = i * 1e-3
                    samples.push(i * ms, tick - 1, (0.1 * math.sin(68.0 * t),
                                                    6.8 * math.cos(68.0 * t), 0.0, 0.0),
                                 50 * ms)
            start = time.thread_time_ns()          # CPU time: not the VM's preemptions
            stepper.tick(tick)
            elapsed = time.thread_time_ns() - start
            if k == 40 + instants:
                corrections.append(elapsed)
            elif k > 10:
                ordinary.append(elapsed)
        assert stepper.counts['corrections'] == 1, stepper.counts
    base = float(np.median(ordinary))
    return ((float(np.median(corrections)) - base) / 1000,
            (float(np.percentile(corrections, 99)) - base) / 1000)


def _within_limit(values):
    """Return the cells of the loads within extrapolation_limit: C_N, C_M rms, max (share)."""
    if 'within' not in values:
        return 'n/a'
    return (' '.join(f"{values['within'][name][i]:6.3f}" for name in ('cn', 'cm')
                     for i in (0, 1))
            + f" ({100 * values['within_share']:.2f} %; {values['held_outside']} held outside "
            'stalls)')


def _seconds_ns(node_args, name):
    """Return the time parameter ``name`` [ns] a node started with ``node_args`` runs with."""
    from airfoil_ros.nodes.parameters import defaults
    # The last assignment wins, as for the node.
    given = [argument for argument in node_args if argument.startswith(f'{name}:=')]
    seconds = float(given[-1].split(':=')[1]) if given else defaults()[name]
    return round(seconds * 1e9)


def run_fidelity_benchmarks(node_rates, motion_rates, duration_s, modes=None,
                            extra_args=(), print_line=print):
    """Print live against offline error for each input mode, motion rate and node rate."""
    unknown = [mode for mode in modes or () if mode not in FIDELITY_MODES]
    if unknown:
        raise ValueError(f'--modes {unknown}: not among the fidelity cases '
                         + ', '.join(map(repr, FIDELITY_MODES)))
    print_line(f'airloads_node fidelity benchmark: {duration_s:g} s a case, demo motion '
               '(Fig. 8 case: M 0.4, k 0.075, 92 samples a cycle at 1 kHz) from motion_node '
               'in another process')
    median, p99 = correction_cost_us()
    print_line(f'  a correction of 20 extrapolated instants (stepping.Stepper, in this '
               f'process): {median:.0f} us median, {p99:.0f} us p99 of CPU time beyond an '
               'ordinary tick')
    from airfoil_ros.model import AirfoilParams
    from airfoil_ros.tools.fidelity import discretization_figures
    for node_rate in node_rates:
        per_cycle, figures = discretization_figures(AirfoilParams(), 0.4, 0.075, node_rate)
        print_line(f'  offline at {node_rate:g} Hz ({per_cycle:.0f} samples a cycle), harmonic '
                   'pitch against the closed form: ' + ', '.join(
                       f'C_{name[1:].upper()} phase {phase:+.2f} deg, amplitude {gain:+.2f} %'
                       for name, (phase, gain) in figures.items()))
    print_line(FIDELITY_HEADER)
    for node_rate in node_rates:
        for motion_rate in motion_rates:
            for mode in modes or FIDELITY_MODES:
                live, offline, values = fidelity_case(mode, node_rate, motion_rate,
                                                      duration_s, extra_args)
                cells = ' | '.join(
                    ' '.join(f'{live[name][i]:6.3f} / {offline[name][i]:6.3f}'
                             for i in (0, 1)) for name in ('cn', 'cm'))
                underruns = values.get('input_underruns', 'n/a')
                late = str(values.get('published_late', 'n/a'))
                wait = values.get('input_wait_max_ms', 'n/a')
                extrapolation = ' '.join(
                    f'{str(values.get(key, "n/a")):>{width}s}' for key, width in (
                        ('input_extrapolated', 6), ('input_extrapolated_beyond_limit', 6),
                        ('corrections', 5), ('input_latency_p999_ms_total', 8),
                        ('input_later_than_delay_percent_total', 7)))
                age = values.get('input_age_mean_ms', 'n/a')
                outside = str(values.get('underruns_outside', 'n/a'))
                print_line(f'  {mode:27s} {node_rate:5.0f} {motion_rate:6.0f} | {cells} | '
                           f"{underruns:>9s} {outside:>7s} {values['floor_stalls']:6d} "
                           f"{str(values.get('samples_lost', 'n/a')):>4s} "
                           f"{late:>8s} {wait:>7s} {age:>6s} {values['missed_compared']:6d} "
                           f"{values['floor_missed']:5d} "
                           f"{values['input_gap_max_ms']:6.1f} | {extrapolation} | " + ' '.join(
                               f"{values['outside'][name][i]:6.3f}" for name in ('cn', 'cm')
                               for i in (0, 1)) + f" ({100 * values['outside_share']:.0f} %) | "
                           + _within_limit(values))
