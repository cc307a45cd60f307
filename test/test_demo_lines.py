# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The demo's summary lines: ticks run and missed, and whether the machine kept up."""

from airfoil_ros.tools.demo import airloads
import pytest


@pytest.mark.parametrize(('values', 'expected'), [
    ({'ticks_total': '9600', 'missed_ticks_total': '400', 'published_total': '10000',
      'input_extrapolated_beyond_limit': '0'}, 'verdict: ok'),
    ({'ticks_total': '9400', 'missed_ticks_total': '600', 'published_total': '10000',
      'input_extrapolated_beyond_limit': '0'}, '600 of 10000 ticks missed'),
    ({'ticks_total': '10000', 'missed_ticks_total': '0', 'published_total': '10000',
      'input_extrapolated_beyond_limit': '11'}, '11 of 10000 instants held'),
    ({'ticks_total': '10000', 'missed_ticks_total': '0', 'published_total': '10000',
      'input_extrapolated_beyond_limit': '10'}, 'verdict: ok'),
], ids=['4-percent-missed', '6-percent-missed', 'held-above-0.1-percent',
        'held-at-0.1-percent'])
def test_the_verdict_names_what_spoiled_a_run(values, expected):
    line = airloads._verdict_line(values)
    assert expected in line
    assert line.startswith('verdict: ok') == (expected == 'verdict: ok')


def test_the_node_line_gives_the_missed_ticks_as_a_share_of_the_due_ones():
    line = airloads._node_line({'rate_hz_achieved': '578.5', 'ticks_total': '5445',
                                'missed_ticks_total': '3967'})
    assert '5445 ticks run, 3967 missed (42.1 % of 9412 due)' in line
