# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros``: command-line tools around the airload model.

This module only parses: each command names the function that runs it as
``'module:function'`` (imported when the command runs, so that ``--help`` and the
light commands start without rclpy or matplotlib).
"""

import argparse
import importlib
import math
import os
import signal
import sys
import warnings

from airfoil_ros.model import AirfoilParams


def _positive(kind):
    """Return an argparse type: a finite ``kind`` > 0, else a message naming the value."""
    def convert(text):
        value = kind(text)
        if not 0 < value < math.inf:
            raise argparse.ArgumentTypeError(f'{text} is not a finite number > 0')
        return value
    convert.__name__ = f'positive {kind.__name__}'
    return convert


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (the usage stays in ``--help``)."""

    def error(self, message):
        """Print ``prog: message`` and exit with 2, as argparse does, without the usage."""
        self.exit(2, f'{self.prog}: {message} (see {self.prog} --help)\n')


def build_parser():
    """Build the ``airfoil-ros`` argument parser."""
    parser = _OneLineParser(prog='airfoil-ros', description=__doc__)
    commands = parser.add_subparsers(dest='command', required=True)

    sub = commands.add_parser('freq', help='frequency response table (paper Figs. 5-6)')
    sub.add_argument('--mach', type=float, required=True, help='Mach number, 0 < M < 1')
    sub.add_argument('--k', type=float, nargs='+', help='reduced frequencies')
    sub.add_argument('--motion', default='pitch', choices=('pitch', 'plunge', 'alpha', 'q'))
    sub.add_argument('--chord', type=float, default=AirfoilParams.chord, help='[m]')
    sub.add_argument('--speed-of-sound', type=float, default=AirfoilParams.speed_of_sound,
                     help='[m/s]')
    sub.add_argument('--x-ac', type=float, default=AirfoilParams.x_ac,
                     help='aerodynamic centre [fraction of chord]')
    sub.add_argument('--kr', type=float, default=AirfoilParams.kr,
                     help='noncirculatory time-constant factor')
    sub.add_argument('--csv', help='also write the table to this CSV file')
    sub.add_argument('--plot', help='also plot to this PNG file (needs matplotlib)')
    sub.set_defaults(run='airfoil_ros.tools.freq:freq')

    sub = commands.add_parser('demo', help='stream airloads on a demo motion (Fig. 8 case)')
    sub.add_argument('--duration', type=_positive(float), default=10.0,
                     help='seconds to run')
    sub.add_argument('--mcap', default='', help='log the run to this MCAP file or folder '
                     '(and plot live against offline beside it)')
    sub.add_argument('--inputs', default='joint_states',
                     choices=('joint_states', 'stamped', 'topics'),
                     help='how motion_node feeds airloads_node (default: stamped joint '
                     'states, input_delay 2 ms)')
    sub.add_argument('--case', default='motion', choices=('motion', 'flutter', 'wing'),
                     help='flutter: section_node + airloads_node, an aeroelastic loop; wing: '
                     'one airloads_node stepping 20 sections (doc/wing.md)')
    sub.add_argument('--speed-ratio', type=float, default=0.9,
                     help='--case flutter: flow speed / the loop flutter speed')
    sub.set_defaults(run='airfoil_ros.tools.demo.command:demo')

    sub = commands.add_parser('flutter', help='flutter and divergence of a typical section')
    sub.add_argument('--section', help='section YAML (default: Hodges & Pierce, '
                     'config/sections/hodges_pierce.yaml)')
    sub.add_argument('--aero', default='ln', choices=('ln', 'jones', 'theodorsen'),
                     help='Leishman-Nguyen, Jones (state space) or Theodorsen (k method)')
    mach = sub.add_mutually_exclusive_group()
    mach.add_argument('--mach', type=float, help='ln: hold this Mach number while V varies')
    mach.add_argument('--matched', action='store_true',
                      help='ln: M = V / a at every speed (the default)')
    sub.add_argument('--plot', help='write the V-g / V-omega plot to this PNG')
    sub.set_defaults(run='airfoil_ros.tools.flutter:command')

    sub = commands.add_parser('replay', help='re-run the model on bags and compare')
    sub.add_argument('bag', nargs='+', help='.mcap files or bag folders written by '
                     'airloads_node (each replayed in turn; exit code: the worst)')
    sub.add_argument('--tolerance', type=float, default=1e-9,
                     help='largest accepted |replayed - recorded| (exit 1 above)')
    sub.add_argument('--plot', help='plot recorded and replayed loads to this PNG')
    sub.add_argument('--namespace', help='replay the node of this namespace (default: the '
                     'one airloads topic of the bag, under any namespace)')
    sub.set_defaults(run='airfoil_ros.tools.bags:replay')

    sub = commands.add_parser('info', help="a bag's topics, counts, duration, parameters")
    sub.add_argument('bag', nargs='+', help='.mcap files or bag folders')
    sub.set_defaults(run='airfoil_ros.tools.bags:info')

    sub = commands.add_parser('play', help="publish a bag's input topics in real time")
    sub.add_argument('bag')
    sub.add_argument('--rate', type=_positive(float), default=1.0,
                     help='playback speed factor')
    sub.add_argument('--clock', action='store_true',
                     help='also publish /clock at every recorded tick time')
    sub.add_argument('--namespace', help='play the inputs recorded under this namespace '
                     '(needed when the bag has several)')
    sub.set_defaults(run='airfoil_ros.tools.bags:play')

    sub = commands.add_parser('reindex', help='complete copy of a bag whose writer was killed')
    sub.add_argument('bag', help='an .mcap file or a bag folder (read, never changed)')
    sub.add_argument('out', nargs='?',
                     help='the bag folder to write (default: <bag name>_reindexed beside it; '
                     'an existing one is not overwritten: _1, _2, ... is used)')
    sub.set_defaults(run='airfoil_ros.tools.bags:reindex')

    sub = commands.add_parser('validate', help="run the paper's cases: bags, plots, checks")
    sub.add_argument('--out', default='validation', help='folder for the bags and plots')
    sub.add_argument('--frames', action='store_true',
                     help='also compare both models with the NASA oscillating-airfoil frames '
                          "(McAlister 1982): loops, rms table, the stall model's accuracy "
                          'targets (reported; exit 1 only when a validation case fails)')
    sub.set_defaults(run='airfoil_ros.tools.validate.command:validate')

    from airfoil_ros.tools.calibrate import add_parser as add_calibrate_parser
    add_calibrate_parser(commands)

    sub = commands.add_parser('bench', help='model speed and memory figures')
    sub.add_argument('--repeats', type=_positive(int), default=5, help='runs per figure')
    sub.add_argument('--node', action='store_true',
                     help='benchmark airloads_node in real time instead of the model')
    sub.add_argument('--rates', type=_positive(float), nargs='+',
                     help='--node: tick rates [Hz] (default 1000 2000 5000; --fidelity '
                     '1000 2000)')
    sub.add_argument('--fidelity', action='store_true',
                     help='--node: live loads against the offline solution, by input mode')
    sub.add_argument('--sections', type=_positive(int), nargs='+',
                     help='--node: a wing of N sections in one node, for each N (e.g. 1 10 '
                     '50 200 1000; --rates default 1000, and 500 from 1000 sections on); '
                     '--batch, --wing-tick: the N to time')
    sub.add_argument('--motion-rates', type=_positive(float), nargs='+',
                     default=[1000.0, 500.0], help='--fidelity: motion_node rates [Hz]')
    sub.add_argument('--modes', nargs='+',
                     help="--fidelity: the input modes to run (default all: 'topics', 'topics "
                     "q=derivative', 'stamped delay 0', 'stamped delay 2ms', 'joint_states "
                     "2ms', 'stamped 2ms wait', 'joint_states 2ms wait', 'stamped 2ms wait "
                     "cubic', 'joint_states 2ms wait cubic')")
    sub.add_argument('--duration', type=_positive(float), default=30.0,
                     help='--node: seconds a case')
    sub.add_argument('--variants', nargs='+', default=['thread+events'],
                     choices=('thread+events', 'thread+single', 'timer+events',
                              'timer+single'),
                     help='--node: tick source + executor designs to compare')
    sub.add_argument('--log-compare', action='store_true',
                     help='--node: run every case with MCAP logging off, then on')
    sub.add_argument('--aeroelastic', action='store_true',
                     help='coupled matrices, sweep and flutter costs; the section_node + '
                     'airloads_node loop at 1 kHz for --duration seconds')
    sub.add_argument('--log', action='store_true',
                     help='MCAP logger throughput and replay speed instead of the model')
    sub.add_argument('--table', action='store_true',
                     help='load time and memory of a 10^6-row airfoil table (CSV)')
    sub.add_argument('--batch', action='store_true',
                     help='the step of N sections at once (BatchModel, offline) against N '
                     'Model steps, for --sections N... (default 1 10 50 200 1000)')
    sub.add_argument('--wing-tick', action='store_true',
                     help="a wing node's tick, offline, part by part, for --sections N...")
    sub.add_argument('--wing-profile', action='store_true',
                     help="where a wing node's tick time goes, in real time, part by part "
                     '(the first of --sections, default 200; the first of --rates; '
                     '--duration)')
    sub.add_argument('--extrapolation', nargs='+', metavar='LOG',
                     help='replay logs of underrun_policy extrapolate with each '
                     'extrapolation (prediction, hermite, quadratic, linear): errors by '
                     'distance past the newest sample')
    sub.add_argument('--set', action='append', metavar='NAME:=VALUE',
                     help='--node: another airloads_node parameter (repeatable)')
    sub.add_argument('--realtime-priority', type=int, default=0,
                     help='--node: SCHED_FIFO priority of the tick thread (0 = off)')
    sub.set_defaults(run='airfoil_ros.tools.bench.command:bench')
    return parser


def _command(path):
    """Import the function ``'module:function'`` that runs a command."""
    module, _, name = path.partition(':')
    return getattr(importlib.import_module(module), name)


def main(argv=None):
    """Entry point of ``airfoil-ros``: one line and exit code 2 for every error.

    Bad input (ValueError: BagError, ModelInputError, ParameterError, ...) and
    OSError are stated in one line (a closed stdout, ``| head``, ends quietly with
    141); any other exception too, named as an
    internal error, never as a traceback. What a bag reader could not read
    (``BagReadWarning``) is printed once per note, as it is found.
    """
    args = build_parser().parse_args(argv)
    prefix = f'airfoil-ros {args.command}'
    shown = set()

    def show_note(message, category, *details):
        if category.__name__ != 'BagReadWarning':
            return default_show(message, category, *details)
        if str(message) not in shown:
            shown.add(str(message))
            print(f'{prefix}: could not read everything: {message}', file=sys.stderr)

    with warnings.catch_warnings():
        default_show = warnings.showwarning
        warnings.simplefilter('always', UserWarning)
        warnings.showwarning = show_note
        try:
            status = _command(args.run)(args)
            sys.stdout.flush()              # a reader gone (`| head`) shows here, not at exit
            return status
        except KeyboardInterrupt:
            return 130
        except BrokenPipeError:
            # The reader of stdout went away (`airfoil-ros info bag | head`): stop quietly,
            # as cat and ls do, with the exit status of a process ended by SIGPIPE.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + signal.SIGPIPE
        except (ValueError, OSError) as error:
            print(f'{prefix}: {error}', file=sys.stderr)
        except Exception as error:  # noqa: B902 (one line, never a traceback)
            print(f'{prefix}: internal error {type(error).__name__}: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
