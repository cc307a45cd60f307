# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros bench``: which benchmark the options ask for."""


def bench(args):
    """Print the model's (or with ``--node``, the node's) benchmark figures."""
    if args.node:
        from airfoil_ros.tools.bench.fidelity import run_fidelity_benchmarks
        from airfoil_ros.tools.bench.node import run_node_benchmarks
        extra = ['-p', f'realtime_priority:={args.realtime_priority}']
        for assignment in args.set or ():
            extra += ['-p', assignment]
        if args.sections:
            from airfoil_ros.tools.bench.wing import run_section_benchmarks
            run_section_benchmarks(args.sections, args.rates, args.duration, extra)
            return 0
        if args.fidelity:
            run_fidelity_benchmarks(args.rates or [1000.0, 2000.0], args.motion_rates,
                                    args.duration, args.modes, extra)
            return 0
        run_node_benchmarks(args.rates or [1000.0, 2000.0, 5000.0], args.duration,
                            args.variants, extra,
                            log_compare=args.log_compare)
        return 0
    if args.aeroelastic:
        from airfoil_ros.tools.bench.aeroelastic import run_aeroelastic_benchmarks
        run_aeroelastic_benchmarks(args.duration, args.repeats)
        return 0
    if args.batch or args.wing_tick:
        from airfoil_ros.tools.bench import batch, wing_tick
        argv = ['--repeats', str(min(args.repeats, 3))]
        if args.sections:
            argv += ['--sections', *map(str, args.sections)]
        return (batch if args.batch else wing_tick).main(argv)
    if args.wing_profile:
        from airfoil_ros.tools.bench import wing_profile
        return wing_profile.main(['--sections', str((args.sections or [200])[0]),
                                  '--rate', str((args.rates or [1000.0])[0]),
                                  '--duration', str(args.duration)])
    if args.extrapolation:
        from airfoil_ros.tools.bench.extrapolation import main
        return main(args.extrapolation)
    if args.table:
        from airfoil_ros.tools.bench.table import run_table_benchmarks
        run_table_benchmarks(repeats=args.repeats)
        return 0
    if args.log:
        from airfoil_ros.tools.bench.log import logger_throughput, replay_speed
        rate, size = logger_throughput()
        print(f'MCAP logger (BagWriter, zstd chunks): {rate:,.0f} messages/s sustained, '
              f'{size / 200_000:.1f} bytes a message on disk')
        decoded, samples, error = replay_speed()
        print(f'bag decoding (columns.read_columns, /airloads + 3 input topics): '
              f'{decoded:,.0f} samples/s')
        print(f'replay (read bag + simulate + compare): {samples:,.0f} samples/s, '
              f'max error {error:.1e}')
        return 0
    from airfoil_ros.tools.bench.model import run_model_benchmarks
    run_model_benchmarks(repeats=args.repeats)
    return 0
