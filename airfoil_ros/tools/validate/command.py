# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros validate``: the paper's cases, the flutter cases, the stall frames."""

from pathlib import Path


def validate(args):
    """Run the paper's cases, write each as a bag and a plot, print pass/fail."""
    from airfoil_ros.tools.validate.cases import all_cases, plot_case, write_case_bag
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    failures = 0
    for case in all_cases():
        bag = out / f'{case.name}.mcap'
        bag.unlink(missing_ok=True)       # regenerated output (a log is never overwritten)
        bag = write_case_bag(bag, case)
        plot_case(out / f'{case.name}.png', case)
        print(f"{'PASS' if case.passed else 'FAIL'}  {case.title}  ({bag.name})")
        for check in case.checks:
            print(f"      {'ok ' if check.passed else 'BAD'} {check.description}: "
                  f'{check.value:.6g} {check.criterion}')
        failures += not case.passed
    from airfoil_ros.tools.validate.flutter_cases import validate_flutter
    failures += validate_flutter(out)
    verdict = f'{failures} of the cases failed' if failures else 'all validation cases passed'
    if args.frames:
        from airfoil_ros.tools.validate.stall_cases import validate_frames
        frames_dir = out / 'mcalister'
        frames_dir.mkdir(exist_ok=True)
        missed = validate_frames(frames_dir)
        # The stall model's accuracy targets are reported, not a failure of the command:
        # a model short of its targets is a finding, a case that fails is a defect.
        verdict += (f'; {missed} accuracy targets of the stall model not met (NOT MET above)'
                    if missed else '; every accuracy target of the stall model met')
    # One verdict, last; the exit code is 1 when a validation case failed.
    print(verdict + (': exit 1' if failures else ''))
    return 1 if failures else 0
