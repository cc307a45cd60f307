# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The examples in the model's docstrings run and print what they show (issue 18.6).

pytest.ini collects ``test/`` only, without ``--doctest-modules``: this test runs
the docstring examples of every module of ``airfoil_ros.model`` with doctest.
"""

import doctest
import importlib
import pkgutil

import airfoil_ros.model
import pytest

MODULES = sorted(name for _, name, _ in pkgutil.iter_modules(airfoil_ros.model.__path__))
# The public entry points that must carry a runnable example.
EXAMPLES = (('attached', 'Model'), ('attached', 'simulate'),
            ('attached', 'frequency_response'), ('aeroelastic', 'flutter'),
            ('batch', 'BatchModel'))


@pytest.mark.parametrize('name', MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(f'airfoil_ros.model.{name}')
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f'{result.failed} of {result.attempted} examples failed'


@pytest.mark.parametrize(('module', 'name'), EXAMPLES, ids=[f'{m}.{n}' for m, n in EXAMPLES])
def test_entry_point_has_an_example(module, name):
    item = getattr(importlib.import_module(f'airfoil_ros.model.{module}'), name)
    examples = doctest.DocTestParser().get_examples(item.__doc__)
    assert len(examples) >= 2, f'{module}.{name} has {len(examples)} example lines'
