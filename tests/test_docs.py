"""The docs: every relative link resolves to a file of the repository, and the two entry pages stay short."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])

#: ``[text](target)`` and ``![alt](target)``, the target up to a space (an optional "title") or ``)``.
LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"`[^`\n]*`")
EXTERNAL = re.compile(r"^(https?:|mailto:)", re.IGNORECASE)


def relative_links(text: str) -> list:
    """The relative link targets of a markdown text (code blocks and code spans are not links)."""
    text = CODE_SPAN.sub("", FENCE.sub("", text))
    return [t for t in LINK.findall(text) if not EXTERNAL.match(t)]


def broken_links(page: Path, root: Path = ROOT) -> list:
    """``target`` of every relative link of ``page`` whose file (the part before ``#``) is not a file under ``root``."""
    broken = []
    for target in relative_links(page.read_text(encoding="utf-8")):
        path = target.split("#", 1)[0]
        if not path:  # an anchor in the page itself
            continue
        resolved = (page.parent / path).resolve()
        if not resolved.is_file() or not resolved.is_relative_to(root.resolve()):
            broken.append(target)
    return broken


def test_the_pages_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in PAGES}
    assert {"README.md", "docs/maps_and_speed.md", "docs/conventions.md", "docs/notes/README.md"} <= names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_resolves_to_a_file(page):
    assert broken_links(page) == []


def test_a_broken_link_is_found(tmp_path):
    page = tmp_path / "docs" / "page.md"
    page.parent.mkdir()
    (tmp_path / "docs" / "there.md").write_text("# there\n")
    page.write_text("[ok](there.md), [ok too](there.md#a-section), [self](#top), ![pic](missing.png),\n"
                    "[gone](nowhere.md#x), [web](https://example.org/x.md), [mail](mailto:a@b.c),\n"
                    "`[not a link](in_code.md)`\n\n```\n[nor this](in_fence.md)\n```\n")
    assert broken_links(page, tmp_path) == ["missing.png", "nowhere.md#x"]
    assert broken_links(page, tmp_path / "docs" / "elsewhere") == ["there.md", "there.md#a-section", "missing.png",
                                                                   "nowhere.md#x"]  # outside the repository


def test_a_folder_is_not_a_file(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "sub").mkdir()
    page.write_text("[folder](sub/)\n")
    assert broken_links(page, tmp_path) == ["sub/"]


@pytest.mark.parametrize("name, limit", [("README.md", 7 * 1024), ("docs/maps_and_speed.md", 10 * 1024)])
def test_the_entry_pages_stay_short(name, limit):
    size = (ROOT / name).stat().st_size
    assert size <= limit, f"{name} is {size} bytes, more than {limit}: move the detail to docs/"
