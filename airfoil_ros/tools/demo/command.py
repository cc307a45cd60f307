# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros demo``: the motion demo or the flutter demo."""


def demo(args):
    """Run motion_node driving airloads_node with a live summary; exit 1 if its log failed."""
    if args.case == 'wing':
        from airfoil_ros.tools.demo.wing import run_wing_demo
        return run_wing_demo(args.duration, args.mcap)
    if args.case == 'flutter':
        from airfoil_ros.tools.demo.flutter import run_flutter_demo
        return run_flutter_demo(args.speed_ratio, args.duration, args.mcap)
    from airfoil_ros.tools.demo.airloads import run_demo
    return run_demo(args.duration, args.mcap, inputs=args.inputs)
