"""The READMEs, the docs and the committed reports: every relative link resolves, and no machine
path is named."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import MACHINE_PATH, ROOT

DOCS = [
    ROOT / "README.md",
    ROOT / "docs" / "results" / "README.md",
    ROOT / "docs" / "planning-history.md",
    ROOT / "learned_models" / "README.md",
    *sorted((ROOT / "docs" / "results").glob("*/report.md")),
]
_LINK = re.compile(r"\]\(([^)\s]+)\)")


def relative_links(text: str) -> list[str]:
    """Link targets of a Markdown text that point into the repository (no URL, no anchor-only)."""
    targets = (m.group(1).split("#")[0] for m in _LINK.finditer(text))
    return [t for t in targets if t and "://" not in t and not t.startswith("mailto:")]


def test_relative_links_finds_only_repository_targets() -> None:
    text = "[a](docs/x.md) [b](https://example.org/y) [c](#section) [d](../e.png#top)"
    assert relative_links(text) == ["docs/x.md", "../e.png"]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(doc: Path) -> None:
    text = doc.read_text()
    missing = [t for t in relative_links(text) if not (doc.parent / t).exists()]
    assert not missing, f"{doc.relative_to(ROOT)} links to missing files: {missing}"
    assert not MACHINE_PATH.search(text), f"{doc.relative_to(ROOT)} names a machine path"
