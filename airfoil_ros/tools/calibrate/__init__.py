# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros calibrate``: its arguments (the command is ``calibrate.command``).

Parsing only, no model import, so that ``airfoil-ros --help`` stays fast.
"""

# calibration.DEFAULT_FREE (test_calibration checks that the two agree).
DEFAULT_FREE = ('t_p', 't_f', 't_v', 't_vl', 'delta_alpha1_deg')


def add_parser(commands):
    """Register the ``calibrate`` sub-command on argparse ``commands``."""
    sub = commands.add_parser('calibrate', help='fit the stall constants to measured loops '
                              '(cross-validated by frame)')
    sub.add_argument('frames', nargs='+', help='frame files (McAlister or time-series CSV) '
                     'or folders of them (their *.csv)')
    sub.add_argument('--out', required=True, help='the table file to write: the static '
                     'table with the fitted stall_constants (YAML)')
    sub.add_argument('--table', help='the static table (YAML) the stall model uses '
                     '(default: the shipped NACA 0012 table); its stall_constants are not '
                     'the start')
    sub.add_argument('--free', nargs='+', default=list(DEFAULT_FREE),
                     metavar='NAME', help="constants to fit, by their names in the table's "
                     'stall_constants (doc/dynamic_stall.md lists them), e.g. t_p t_f t_v t_vl '
                     f'x_cp_vortex delta_alpha1_deg (default {" ".join(DEFAULT_FREE)})')
    sub.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                     help="a constant's start value (default: the sources' value, e.g. t_p 1.7, "
                     't_f 3, t_v 6, t_vl 7; the fit prints the start it uses)')
    sub.add_argument('--bounds', action='append', default=[], metavar='NAME=LOW:HIGH',
                     help='bounds of a free constant (default: physical bounds, e.g. lags 0.3 to '
                     '8-30 semichords, delays within the stall break)')
    sub.add_argument('--weights', nargs='+', default=None, metavar='COEF=WEIGHT',
                     help='residual weights of lift, cm, cd (default lift=1 cm=3 cd=0)')
    sub.add_argument('--objective', choices=('squares', 'rms'), default='squares',
                     help="what the fit minimizes: the sum of the frames' squared rms errors "
                     '(default) or of their rms errors')
    sub.add_argument('--folds', type=int, default=5, help='k of the cross-validation by '
                     'frame (0: none; default 5)')
    sub.add_argument('--seed', type=int, default=0, help='seed of the fold split')
    sub.add_argument('--mach-window', nargs=2, type=float, metavar=('LOW', 'HIGH'),
                     help='use only the frames with Mach in [LOW, HIGH] (the others are '
                     'listed and left out)')
    sub.add_argument('--cycles', type=int, default=3, help='cycles run per sinusoid frame '
                     '(compared over the last; default 3)')
    sub.add_argument('--samples-per-cycle', type=int, default=500,
                     help='model steps per cycle of a sinusoid frame (default 500)')
    sub.add_argument('--max-evaluations', type=int, default=200,
                     help='evaluations at trial points per fit (default 200)')
    sub.add_argument('--tolerance', type=float, default=1e-4,
                     help='ftol = xtol of the fit (default 1e-4)')
    sub.add_argument('--restarts', type=int, default=0, help='restart the fit from its result '
                     'up to this many times while the cost falls by more than the tolerance '
                     '(default 0)')
    sub.add_argument('--jobs', type=int, default=1, choices=(1, 2),
                     help='processes for the folds')
    sub.add_argument('--plot', help='write a PNG grid of the loops (data, before, after)')
    sub.set_defaults(run='airfoil_ros.tools.calibrate.command:calibrate')
    return sub
