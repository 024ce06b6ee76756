"""The documentation's cross-references resolve (docs/index.md, "How the code cites these pages").

* every ``docs/<page>.md §n`` in the code, the READMEs and docs/ (and every bare ``§m``
  chained right after it, as in ``docs/method.md §5.9-§5.11`` or ``§3 and §5.2``) names an
  existing numbered heading of that page, and every ``docs/<page>.md`` mentioned exists;
* inside docs/, ``[page.md](page.md) §n`` resolves against the linked page and a bare ``§n``
  against the page it appears on;
* relative Markdown links point at existing files (and ``#anchors`` at existing headings);
* docs/index.md's section index lists exactly the numbered headings of every page;
* no Python file points at the design notes outside the repository.

Each failure lists the unresolved references as ``file:line: reference``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Not part of the project's sources: environments, build output, caches, generated results.
SKIP_DIRS = {".git", "build", "results", "runs", "out", "node_modules", "__pycache__"}

SECTION = r"§(\d+(?:\.\d+)*)"
#: What may stand between two sections of one chained reference: ``-``, ``,``, ``and``, ...
#: (also across a line break of a comment, ``#`` / ``#:``).
CHAIN = re.compile(r"(?:\s|#:?)*(?:[-–—,;/&]|\band\b|\bor\b)?(?:\s|#:?)*" + SECTION)
DOC_REF = re.compile(r"(?<![\w/.-])docs/([\w-]+)\.md[`'\"]*[ \t]*" + SECTION)
DOC_MENTION = re.compile(r"(?<![\w/.-])docs/([\w.-]+(?:/[\w.-]+)*\.md)\b")
LINK = re.compile(r"!?\[[^\]\n]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
LINK_REF = re.compile(r"\[[^\]\n]*\]\(([\w-]+\.md)\)[ \t]*" + SECTION)
HEADING = re.compile(r"^(#{1,6})[ \t]+(.*?)[ \t]*#*[ \t]*$")
FENCE = re.compile(r"^[ \t]*(```|~~~)")
NUMBERED = re.compile(r"(\d+(?:\.\d+)*)\s")
#: Paths of the design notes, which are not in the repository (spelt so that this file passes).
OUTSIDE = ("shared" + "/spec", ".." + "/shared")


def _files(suffix: str) -> list[Path]:
    out = []
    for folder, dirs, names in os.walk(ROOT):
        dirs[:] = [
            d for d in dirs if not (d in SKIP_DIRS or d.startswith(".") or d.endswith(".egg-info"))
        ]
        out += [Path(folder, n) for n in names if n.endswith(suffix)]
    return sorted(out)


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _line(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _blank_fences(text: str) -> str:
    """``text`` with fenced code blocks blanked (line numbers kept)."""
    out, fence = [], None
    for line in text.split("\n"):
        m = FENCE.match(line)
        if fence is None and m:
            fence = m.group(1)
            out.append("")
        elif fence is not None:
            if line.strip().startswith(fence):
                fence = None
            out.append("")
        else:
            out.append(line)
    return "\n".join(out)


def _headings(path: Path) -> list[tuple[int, int, str]]:
    """``(line, level, title)`` of every Markdown heading outside code blocks."""
    out = []
    for i, line in enumerate(_blank_fences(path.read_text(encoding="utf-8")).split("\n"), 1):
        m = HEADING.match(line)
        if m:
            out.append((i, len(m.group(1)), m.group(2)))
    return out


def _slug(title: str) -> str:
    """GitHub's anchor for a heading title."""
    title = re.sub(r"[^\w\- ]", "", title.strip().lower())
    return title.replace(" ", "-")


PAGES = sorted(p.stem for p in DOCS.glob("*.md"))
SECTIONS = {
    page: {
        m.group(1)
        for _, level, title in _headings(DOCS / f"{page}.md")
        if level >= 2 and (m := NUMBERED.match(title + " "))
    }
    for page in PAGES
}


def _chain(text: str, first: re.Match[str]) -> list[tuple[str, int]]:
    """The sections of a reference: its first ``§n`` and the bare ``§m`` chained after it."""
    out = [(first.group(first.re.groups), first.start(first.re.groups) - 1)]
    pos = first.end()
    while m := CHAIN.match(text, pos):
        out.append((m.group(1), m.start(1) - 1))
        pos = m.end()
    return out


def _check_refs(
    path: Path, text: str, pattern: re.Pattern[str], page_of: dict[str, str] | None = None
) -> tuple[list[str], set[int]]:
    """Unresolved ``pattern`` references of ``text`` and the offsets of every ``§`` they used."""
    bad, used = [], set()
    for m in pattern.finditer(text):
        page = m.group(1)
        page = page_of.get(page, page) if page_of else page
        for number, at in _chain(text, m):
            used.add(at)
            if number not in SECTIONS.get(page, set()):
                bad.append(f"{_rel(path)}:{_line(text, at)}: docs/{page}.md §{number}")
    return bad, used


def test_code_and_readme_section_references_resolve() -> None:
    bad = []
    for path in [*_files(".py"), *_files(".md")]:
        if path.parent == DOCS:
            continue
        bad += _check_refs(path, path.read_text(encoding="utf-8"), DOC_REF)[0]
    assert not bad, "unresolved section references:\n" + "\n".join(bad)


def test_docs_section_references_resolve() -> None:
    bad = []
    for page in PAGES:
        path = DOCS / f"{page}.md"
        text = _blank_fences(path.read_text(encoding="utf-8"))
        if page == "index":
            # the section index lists other pages' sections (test_section_index_...)
            text = _section_index_text(text, blank_only=True)
        wrong, used = _check_refs(path, text, DOC_REF)
        bad += wrong
        wrong, used_links = _check_refs(
            path, text, LINK_REF, {f"{p}.md": p for p in PAGES} | {p: p for p in PAGES}
        )
        bad += wrong
        used |= used_links
        # a bare §n (not part of a citation of another page) is a section of this page
        for m in re.finditer(SECTION, text):
            if m.start() in used:
                continue
            for number, at in _chain(text, m):
                used.add(at)
                if number not in SECTIONS[page]:
                    bad.append(f"{_rel(path)}:{_line(text, at)}: §{number} (of {page}.md)")
    assert not bad, "unresolved section references:\n" + "\n".join(sorted(set(bad)))


def test_mentioned_docs_pages_exist() -> None:
    bad = []
    for path in [*_files(".py"), *_files(".md"), ROOT / "pyproject.toml", ROOT / "Makefile"]:
        if not path.exists():
            continue
        text = path.read_text(encoding="utf-8")
        for m in DOC_MENTION.finditer(text):
            if not (DOCS / m.group(1)).is_file():
                bad.append(f"{_rel(path)}:{_line(text, m.start())}: docs/{m.group(1)}")
    assert not bad, "missing documentation pages:\n" + "\n".join(bad)


def test_relative_markdown_links_resolve() -> None:
    bad = []
    for path in _files(".md"):
        text = _blank_fences(path.read_text(encoding="utf-8"))
        text = re.sub(r"`[^`\n]*`", lambda m: " " * len(m.group()), text)
        for m in LINK.finditer(text):
            target = m.group(1)
            if re.match(r"[a-z][a-z0-9+.-]*:", target, re.IGNORECASE):
                continue  # http:, https:, mailto:, ...
            file, _, anchor = target.partition("#")
            dest = (path.parent / file).resolve() if file else path
            where = f"{_rel(path)}:{_line(text, m.start())}: {target}"
            if not dest.exists():
                bad.append(where)
            elif anchor and dest.suffix == ".md":
                if anchor not in {_slug(t) for _, _, t in _headings(dest)}:
                    bad.append(where + " (no such heading)")
    assert not bad, "broken relative links:\n" + "\n".join(bad)


def test_no_references_outside_the_repository() -> None:
    bad = []
    for path in _files(".py"):
        for i, line in enumerate(path.read_text(encoding="utf-8").split("\n"), 1):
            for needle in OUTSIDE:
                if needle in line:
                    bad.append(f"{_rel(path)}:{i}: {needle}")
    assert not bad, "references to files outside the repository:\n" + "\n".join(bad)


def test_every_heading_is_numbered() -> None:
    bad = []
    for page in PAGES:
        if page == "index":
            continue
        parent = ""
        for line, level, title in _headings(DOCS / f"{page}.md"):
            if level == 1:
                continue
            m = NUMBERED.match(title + " ")
            number = m.group(1) if m else ""
            if not m or number.count(".") != level - 2:
                bad.append(f"docs/{page}.md:{line}: {'#' * level} {title}")
            elif level == 2:
                parent = number
            elif not number.startswith(parent + "."):
                bad.append(f"docs/{page}.md:{line}: {title} (not under §{parent})")
    assert not bad, "headings without their section number:\n" + "\n".join(bad)


def _section_index_text(text: str, blank_only: bool = False) -> str:
    """The "Section index" part of docs/index.md (or the page with it blanked)."""
    m = re.search(r"^###? [^\n]*Section index[^\n]*\n(.*?)(?=^#)", text, re.MULTILINE | re.DOTALL)
    assert m, "docs/index.md has no 'Section index'"
    if blank_only:
        part = re.sub(r"[^\n]", " ", m.group(1))
        return text[: m.start(1)] + part + text[m.end(1) :]
    return m.group(1)


def test_section_index_matches_the_headings() -> None:
    text = (DOCS / "index.md").read_text(encoding="utf-8")
    listed: dict[str, set[str]] = {}
    for item in re.split(r"^- ", _section_index_text(text), flags=re.MULTILINE)[1:]:
        m = re.match(r"\*\*([\w-]+)\.md:?\*\*", item)
        assert m, f"section index entry without a page: {item[:60]!r}"
        listed[m.group(1)] = set(re.findall(SECTION, item))
    pages = set(PAGES) - {"index"}
    assert set(listed) == pages, (
        f"pages in the section index: {sorted(listed)}, docs/: {sorted(pages)}"
    )
    bad = [
        f"docs/index.md: {page}.md: missing {sorted(SECTIONS[page] - got)}, "
        f"no such heading {sorted(got - SECTIONS[page])}"
        for page, got in sorted(listed.items())
        if got != SECTIONS[page]
    ]
    assert not bad, "section index differs from the headings:\n" + "\n".join(bad)
    contents = set(re.findall(r"^\| \[([\w-]+)\.md\]", text, re.MULTILINE))
    assert contents == pages, f"Contents table lists {sorted(contents)}, docs/ has {sorted(pages)}"
