#!/usr/bin/env python3
# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Write doc/parameters.md from the nodes' parameter tables.

Usage::

    .venv/bin/python scripts/write_parameter_docs.py [--check]

Run it after changing a parameter table; ``--check`` exits 1 when the file is not what
the tables give (test/test_readme.py runs the same comparison).
"""

import argparse
from importlib import import_module
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / 'doc' / 'parameters.md'
COMMAND = '.venv/bin/python scripts/write_parameter_docs.py'

# (node, module holding its ParameterSpec table, the table's name, what to say first)
NODES = (
    ('airloads_node', 'airfoil_ros.nodes.parameters', 'PARAMETERS',
     'Every parameter has one ROS type (a number and a table are two parameters: '
     '`cn_alpha` and `cn_alpha_table`, `x_ac` and `x_ac_table`; an empty table is unused, '
     'a non-empty one replaces the number), so parameter files stack: `--params-file '
     'airloads_node.yaml --params-file measured_tables.yaml` takes the tables of the second '
     'file and the rest of the first. `config/airloads_node.yaml` states every default.'),
    ('motion_node', 'airfoil_ros.nodes.motion_node', 'MOTION_PARAMETERS',
     "The motion's parameters, `rate_hz` and `duration` can change at run time (the motion "
     "is rebuilt on the same clock); `config/demo_motion.yaml` is the demo's case."),
    ('section_node', 'airfoil_ros.nodes.section_parameters', 'SECTION_PARAMETERS',
     'Defaults are the shipped section, `config/sections/hodges_pierce.yaml` (Hodges & '
     "Pierce's typical section at b = 0.15 m)."),
)

HEADER = f"""# Node parameters

<!-- Generated from the parameter tables: do not edit. After changing a table run
     {COMMAND}
     (test/test_readme.py fails while this file is out of date). -->

Regenerate with `{COMMAND}`.

Each node declares its parameters from one table (name, default, range or choices,
description, read-only): the same table gives the ROS descriptors, the validation and
this page. A value of the wrong type is refused by its
declared type, a value out of range returns a reason naming the value and the limit,
and a *read-only* parameter is fixed at start-up. The YAML files in `config/` are keyed
`/**:`, so a node in any namespace reads them.
"""


def render():
    """Return the text of doc/parameters.md."""
    markdown_table = import_module('airfoil_ros.nodes.parameter_spec').markdown_table
    sections = [HEADER]
    for node, module, table, intro in NODES:
        specs = getattr(import_module(module), table)
        sections.append(f'## {node}\n\n{intro}\n\n{markdown_table(specs)}\n')
    return '\n'.join(sections)


def main(argv=None):
    """Write (or with ``--check`` compare) doc/parameters.md; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true',
                        help='exit 1 when doc/parameters.md differs from the tables')
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        if OUTPUT.read_text() != text:
            print(f'{OUTPUT.relative_to(ROOT)} is out of date: run {COMMAND}', file=sys.stderr)
            return 1
        return 0
    OUTPUT.write_text(text)
    print(f'wrote {OUTPUT.relative_to(ROOT)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
