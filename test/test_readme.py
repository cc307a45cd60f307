# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The documentation states what the code does and stays inside the repository.

The README's test command is the one CI runs; its rig example runs against the node
and prints quasi-steady loads; doc/parameters.md is what the parameter tables
generate; every file under doc/ is reachable by links from README.md; every relative
link resolves; no file of the repository names a path outside it.
"""

from importlib.util import module_from_spec, spec_from_file_location
import math
import os
from pathlib import Path
import re
import shlex
import shutil
import signal
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / 'README.md'
DOCUMENTS = sorted([README, *(ROOT / 'doc').glob('*.md')])
# A markdown link or image: [text](target) / ![alt](target).
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')
# Paths that name something outside the repository: the shared folder this project was
# specified from, and absolute paths into the machine it was written on.
OUTSIDE = re.compile(r'(?<![\w.])(?:\.\./)*shared/|/work/|/tmp/|/home/')
TEXT_SUFFIXES = {'.py', '.md', '.yaml', '.yml', '.xml', '.cfg', '.ini', '.txt', '.csv', '.toml'}


def _script(name):
    spec = spec_from_file_location(name, ROOT / 'scripts' / f'{name}.py')
    module = module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _relative_links(document):
    """Return (target path, anchor) of every link of ``document`` inside the repository."""
    links = []
    for target in LINK.findall(document.read_text()):
        if re.match(r'[a-z][a-z0-9+.-]*:', target) or target.startswith('#'):
            continue  # a URL or an anchor in the same page
        path, _, anchor = target.partition('#')
        links.append(((document.parent / path).resolve(), anchor))
    return links


def test_ci_runs_the_readme_test_command():
    commands = re.findall(r'```bash\n(.*?)\n```', README.read_text(), re.S)
    test_command = next(c for c in commands if 'pytest' in c and 'venv' in c)
    assert test_command in (ROOT / '.ci' / 'run').read_text()


@pytest.mark.ros
def test_the_rig_example_runs_against_the_node():
    # The README's node command and its Python block, as a user would run them.
    text = README.read_text()
    command = shlex.split(re.search(r'^\.venv/bin/(airloads_node .*)$', text, re.M).group(1))
    example = re.search(r'```python\n(.*?)```', text, re.S).group(1)
    node = subprocess.Popen([shutil.which(command[0], path=str(Path(sys.executable).parent)),
                             *command[1:]], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        rig = subprocess.run([sys.executable, '-c', example], capture_output=True, text=True,
                             timeout=120)
    finally:
        node.send_signal(signal.SIGINT)
        node.communicate(timeout=60)
    assert rig.returncode == 0, rig.stderr
    lines = re.findall(r'^alpha (\S+)  C_N (\S+)  C_M (\S+)$', rig.stdout, re.M)
    assert len(lines) == 10, rig.stdout
    # 1 Hz on a 0.3 m chord at M 0.3 is k = 0.009: C_N is the steady 2 pi / beta alpha
    # within 0.005 (the closed form's lag); an input underrun during a stall of this
    # machine can spike one load, so 8 lines of 10 must agree.
    slope = 2 * math.pi / math.sqrt(1 - 0.3 ** 2)
    assert all(abs(float(alpha)) <= 0.05 + 1e-4 for alpha, _, _ in lines)
    agree = [abs(float(cn) - slope * float(alpha)) <= 0.01 for alpha, cn, _ in lines]
    assert sum(agree) >= 8, rig.stdout


def test_readme_is_at_most_250_lines():
    assert len(README.read_text().splitlines()) <= 250


def test_parameter_docs_are_what_the_tables_generate():
    writer = _script('write_parameter_docs')
    assert writer.OUTPUT.read_text() == writer.render(), (
        f'doc/parameters.md is out of date: run {writer.COMMAND}')


@pytest.mark.parametrize('document', DOCUMENTS, ids=lambda path: str(path.relative_to(ROOT)))
def test_every_relative_link_resolves(document):
    for path, anchor in _relative_links(document):
        assert path.exists(), f'{document.name} links {path}, which does not exist'
        assert ROOT in path.parents, f'{document.name} links {path}, outside the repository'


def test_every_file_under_doc_is_reachable_from_the_readme():
    reached, queue = {README}, [README]
    while queue:
        for path, _ in _relative_links(queue.pop()):
            if path not in reached:
                reached.add(path)
                if path.suffix == '.md':
                    queue.append(path)
    unreachable = [str(path.relative_to(ROOT)) for path in (ROOT / 'doc').rglob('*')
                   if path.is_file() and path not in reached]
    assert not unreachable, f'not linked from README.md or a page it links: {unreachable}'


def _repository_text_files():
    """Every source, config and document file of the repository (not .git, venv or builds)."""
    skip = {'.git', '.venv', 'build', 'install', 'log', '__pycache__', '.pytest_cache',
            '.hypothesis', 'bags'}
    for folder, folders, files in os.walk(ROOT):
        folders[:] = sorted(name for name in folders
                            if name not in skip and not name.endswith('.egg-info'))
        for name in sorted(files):
            path = Path(folder) / name
            # This file names the patterns it looks for.
            if path.suffix in TEXT_SUFFIXES and path != Path(__file__).resolve():
                yield path


def test_no_file_names_a_path_outside_the_repository():
    found = [f'{path.relative_to(ROOT)}:{number}: {line.strip()}'
             for path in _repository_text_files()
             for number, line in enumerate(path.read_text(errors='replace').splitlines(), 1)
             if OUTSIDE.search(line)]
    assert not found, '\n'.join(found)
