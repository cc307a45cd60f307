# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The CPU cost of one tick of a wing, offline (no ROS, no DDS): what a tick works.

``python -m airfoil_ros.tools.bench.wing_tick [--sections 1 10 50 200 1000] [--ticks 2000]``
builds the node's configuration of ``bench --node --sections`` (``bench.wing``'s
wing: rigid, tapered, twisted, on ``joint_states``, the node's defaults otherwise:
Hermite interpolation, the cubic hold) and runs, for each tick, what the node
does with one ``joint_states`` sample and one tick: the sample's parse and push
(``SectionInputs.sample``, the receive callback's work), ``Stepper.tick`` (the
inputs at the instant and the model's step), the ``airloads`` bytes and the
wrench (``nodes.wing_outputs``' work). It prints the CPU time of each part per
tick [us] (the least over ``--repeats`` runs: on a shared machine the waits for a
core are not the tick's cost). Hot caches: the node's tick thread, woken once a
period, runs colder and slower.
"""

import argparse
import math
import time

from airfoil_ros.bag.joint_state_template import JointStateTemplate
from airfoil_ros.interface import AIRLOADS_FIELDS, AIRLOADS_FRAME
from airfoil_ros.nodes.parameters import defaults, node_config
from airfoil_ros.stepping import Stepper
from airfoil_ros.tools.bench.wing import SECTION_COUNTS, wing_parameters
from airfoil_ros.wing import coefficient_wrench, field_names
import numpy as np
import yaml

__all__ = ['tick_costs', 'main']

MS = 1_000_000
PARTS = ('sample', 'stepper', 'message', 'wrench')


def _wing_run(count):
    values = defaults()
    values.update(yaml.safe_load(wing_parameters(count))['/**']['ros__parameters'])
    return node_config(values)


def tick_costs(count, ticks=2000, repeats=3):
    """Return {part: CPU us a tick} (``PARTS`` and 'total') for a wing of ``count`` sections."""
    config = _wing_run(count)
    stepper = Stepper(config.run)
    aligned = stepper.aligned
    template = JointStateTemplate(field_names(config.wing, AIRLOADS_FIELDS), AIRLOADS_FRAME)
    by_section = template.positions.reshape(count, len(AIRLOADS_FIELDS))
    mach = config.inputs.fixed_mach
    clock = time.process_time
    best = None
    k = 0
    for _ in range(repeats):
        spent = dict.fromkeys(PARTS, 0.0)
        for _ in range(ticks + 20):
            t = k * 1e-3
            theta = 0.07 + 0.05 * math.sin(2.0 * math.pi * 9.0 * t)
            theta_dot = 0.05 * 2.0 * math.pi * 9.0 * math.cos(2.0 * math.pi * 9.0 * t)
            start = clock()
            # (names as a tuple and values as tuples: what bag.record.decode_joint_state gives)
            sample = aligned.sections.sample(('pitch',), (theta,), (theta_dot,), mach)
            aligned.samples.push(k * MS, k * MS + 100_000, sample,
                                 config.inputs.clock_tolerance_ns)
            sampled = clock()
            steps = stepper.tick(k * MS + config.inputs.delay_ns)    # its instant: k ms
            stepped = clock()
            for step in steps:       # as nodes.wing_outputs (one Mach: joint_states)
                np.copyto(by_section, step.values.T)
                template(step.instant_ns)
                built = clock()
                values = step.values
                coefficient_wrench(config.wing, values[3:6], float(values[2, 0]),
                                   config.airfoil.speed_of_sound, config.density)
                spent['message'] += built - stepped
                spent['wrench'] += clock() - built
            spent['sample'] += sampled - start
            spent['stepper'] += stepped - sampled
            k += 1
        per_tick = {part: value / ticks * 1e6 for part, value in spent.items()}
        per_tick['total'] = sum(per_tick.values())
        if best is None or per_tick['total'] < best['total']:
            best = per_tick
    return best


def main(argv=None):
    """Print ``tick_costs`` for each N."""
    parser = argparse.ArgumentParser(prog='python -m airfoil_ros.tools.bench.wing_tick',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--sections', type=int, nargs='+', default=list(SECTION_COUNTS))
    parser.add_argument('--ticks', type=int, default=2000)
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args(argv)
    print('CPU us a tick of a wing, offline: sample (parse + push), Stepper.tick (inputs + '
          'model step), airloads bytes, wrench; the least of the repeats')
    print(f'{"N":>6} ' + ' '.join(f'{part:>8}' for part in PARTS + ('total',)))
    for count in args.sections:
        costs = tick_costs(count, args.ticks, args.repeats)
        print(f'{count:>6} ' + ' '.join(f'{costs[part]:8.1f}' for part in PARTS + ('total',)),
              flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
