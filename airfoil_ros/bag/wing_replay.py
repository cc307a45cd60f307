# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A wing's log as N single-section runs: each section re-run alone by the node's tick.

``section_replay(recording, index)`` rebuilds, from a wing run's log, the
configuration a single-section airloads_node would have had for that section
(its chord, pitch axis, pitch and plunge joints, the node's ``alpha_offset`` plus
its twist; no ``sections``) and re-runs ``replay.replay_run`` (the node's
``stepping.Stepper``) on the logged samples at the logged ticks: what that node
would have computed from the same samples. The wing's own replay
(``replay.compare``) re-runs the wing; this is the independent single-section
reference the demo and the tests sum the wrench of.
"""

from dataclasses import replace
import json

from airfoil_ros.bag.replay import replay_run
from airfoil_ros.wing import logged_wing, METADATA_KEY, section_fields

# The single-section parameters a section's arrays stand for (wing.SECTION_LIMITS order).
_SHARED = (('chords', 'chord'), ('spans', 'span'), ('pitch_axes', 'pitch_axis'),
           ('pitch_joints', 'pitch_joint'), ('plunge_joints', 'plunge_joint'))
_EMPTIED = ('sections', 'section_chords', 'section_spans', 'section_pitch_axes',
            'section_twists', 'section_positions', 'section_pitch_joints',
            'section_plunge_joints')


def section_record(record, index):
    """Return the metadata record of section ``index`` of a wing run, as run alone."""
    wing = logged_wing(record)
    parameters = json.loads(record['node_parameters'])
    for attribute, name in _SHARED:
        parameters[name] = getattr(wing, attribute)[index]
    parameters['alpha_offset'] = parameters['alpha_offset'] + wing.twists[index]
    for name in _EMPTIED:
        parameters[name] = []
    single = {key: value for key, value in record.items() if key != METADATA_KEY}
    single['node_parameters'] = json.dumps(parameters)
    airfoil = json.loads(record['airfoil_params'])
    airfoil['chord'] = wing.chords[index]
    single['airfoil_params'] = json.dumps(airfoil)
    if 'input_config' in record:
        inputs = json.loads(record['input_config'])
        inputs.update(pitch_axis=parameters['pitch_axis'],
                      alpha_offset=parameters['alpha_offset'],
                      pitch_joint=parameters['pitch_joint'],
                      plunge_joint=parameters['plunge_joint'])
        single['input_config'] = json.dumps(inputs)
    return single


def section_replay(recording, index):
    """Re-run section ``index`` of a wing log alone; return its (T, 3) inputs and (T, 4) loads.

    Rows as the wing's logged steps (NaN where the single section gave no step).
    """
    wing = logged_wing(recording.configs[0][1])
    values = section_fields(recording.values, wing.count, recording.values.shape[1]
                            // wing.count)[:, :, index]
    single = replace(recording, values=values, configs=[
        (tick, section_record(record, index)) for tick, record in recording.configs])
    return replay_run(single)
