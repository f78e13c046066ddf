"""The README is the front door and the docs/ pages hold the manual: every link between them resolves.

A link is checked the way a Git host renders it: a relative path must name a file of the repository,
and a ``#fragment`` must be the GitHub anchor of a heading on the page it points to (lower case,
punctuation dropped, spaces as hyphens). The README stays short enough to read in five minutes.
"""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")
README_MAX_LINES = 400


def _anchors(page: Path) -> set[str]:
    out, fence = set(), False
    for line in page.read_text(encoding="utf-8").split("\n"):
        if line.startswith("```"):
            fence = not fence
        m = re.match(r"^#{1,6} (.*)$", line)
        if m and not fence:
            out.add(re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-"))
    return out


def _links(page: Path):
    fence = False
    for n, line in enumerate(page.read_text(encoding="utf-8").split("\n"), 1):
        if line.startswith("```"):
            fence = not fence
            continue
        if not fence:
            for target in LINK.findall(line):
                if not re.match(r"^[a-z]+:", target):  # http:, mailto: are not ours to check
                    yield n, target


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_resolves(page):
    bad = []
    for n, target in _links(page):
        path, _, fragment = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(f"line {n}: {target} (no such file)")
        elif fragment and dest.suffix == ".md" and fragment not in _anchors(dest):
            bad.append(f"line {n}: {target} (no heading with that anchor)")
    assert not bad, "\n".join(bad)


def test_readme_is_a_front_door():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.split("\n")) <= README_MAX_LINES
    assert "make test" in text and "make run" in text
    linked = {t.partition("#")[0] for _, t in _links(ROOT / "README.md") if t.startswith("docs/")}
    assert len({t for t in linked if t.endswith(".md")}) >= 3
