"""The layout tables in the docs are generated from the declarations and kept in step.

Each table sits between ``<!-- layouts: MODULE -->`` and ``<!-- end layouts -->`` in a
docs page. When a declaration changes, rerun this test with ``MAGLEV_UPDATE_DOCS=1`` to
rewrite the blocks, and review the diff.
"""

import os
import re
from pathlib import Path

import pytest

from maglevkit.control.laws import law_tables
from maglevkit.plant import vectors

DOCS = Path(__file__).resolve().parents[1] / "docs"

#: docs page -> (module named in the marker, the generated text).
BLOCKS = {
    "plant.md": ("maglevkit.plant.vectors", vectors.layout_tables),
    "control.md": ("maglevkit.control.laws", law_tables),
}


@pytest.mark.parametrize("page", sorted(BLOCKS))
def test_layout_tables_match_the_declarations(page):
    module, generate = BLOCKS[page]
    path = DOCS / page
    text = path.read_text(encoding="utf-8")
    pattern = re.compile(
        rf"(<!-- layouts: {re.escape(module)} -->\n)(.*?)(\n?<!-- end layouts -->)", re.S
    )
    match = pattern.search(text)
    assert match, f"{page} has no <!-- layouts: {module} --> block"
    want = generate()
    if os.environ.get("MAGLEV_UPDATE_DOCS") == "1":
        path.write_text(text[: match.start(2)] + want + text[match.end(2) :], encoding="utf-8")
    else:
        assert match.group(2) == want, (
            f"{page}'s layout tables differ from the declarations; rerun with "
            "MAGLEV_UPDATE_DOCS=1 and review the diff"
        )
