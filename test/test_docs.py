# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Links into a section of a page land on a heading of that page.

test_readme.py checks that every relative link's file exists; this checks the part after
``#``: a heading renamed in one page must not leave links elsewhere pointing nowhere.
Anchors are GitHub's: the heading in lower case, without the characters that are not
letters, digits, ``-``, ``_`` or spaces, spaces turned into ``-``, and ``-1``, ``-2``...
added to repeated ones.
"""

from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = sorted([ROOT / 'README.md', *(ROOT / 'doc').glob('*.md')])
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')
HEADING = re.compile(r'#{1,6} (.+)')


def anchor(heading):
    """Return the anchor GitHub gives a heading's text."""
    kept = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return kept.replace(' ', '-')


def anchors(document):
    """Return the set of anchors of the headings of ``document`` (not in code blocks)."""
    found, seen, in_code = set(), {}, False
    for line in document.read_text().splitlines():
        if line.startswith('```'):
            in_code = not in_code
        heading = None if in_code else HEADING.match(line)
        if heading:
            name = anchor(heading.group(1))
            count = seen.get(name, 0)
            seen[name] = count + 1
            found.add(name if count == 0 else f'{name}-{count}')
    return found


def section_links(document):
    """Return (target page, anchor) of every link of ``document`` into a section of a page."""
    links = []
    for target in LINK.findall(document.read_text()):
        if re.match(r'[a-z][a-z0-9+.-]*:', target) or '#' not in target:
            continue  # a URL, or a link to a whole file
        path, _, name = target.partition('#')
        page = (document.parent / path).resolve() if path else document
        if page.suffix == '.md':
            links.append((page, name))
    return links


@pytest.mark.parametrize('heading, expected', [
    ('Corrections and extrapolation (2026-12-17, afternoon)',
     'corrections-and-extrapolation-2026-12-17-afternoon'),
    ('Before the fix, on the idle machine (commit d1a3412)',
     'before-the-fix-on-the-idle-machine-commit-d1a3412'),
    ('The static polar above 15.5°, rebuilt (kept)', 'the-static-polar-above-155-rebuilt-kept'),
    ('Static quantities from the table (`airfoil_table.py`)',
     'static-quantities-from-the-table-airfoil_tablepy'),
], ids=('dates-and-commas', 'commit', 'degree-and-dot', 'code-and-underscore'))
def test_anchor_is_githubs(heading, expected):
    assert anchor(heading) == expected


def test_repeated_headings_get_numbered_anchors(tmp_path):
    page = tmp_path / 'page.md'
    page.write_text('# A\n## Speed\n```\n# not a heading\n```\n## Speed\n')
    assert anchors(page) == {'a', 'speed', 'speed-1'}


@pytest.mark.parametrize('document', DOCUMENTS, ids=lambda path: str(path.relative_to(ROOT)))
def test_every_link_into_a_section_lands_on_a_heading(document):
    missing = [f'{page.relative_to(ROOT)}#{name}' for page, name in section_links(document)
               if page.exists() and name not in anchors(page)]
    assert not missing, f'{document.name} links sections that no heading has: {missing}'
