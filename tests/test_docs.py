"""The documentation that ships with the project holds together: every relative link of README.md
and docs/ resolves (file and heading), every docs/ section the code and tests cite exists, no
reference to a specification or an issue tracker the user does not have remains, and docs/cli.md
documents exactly the command line the parser has — every command and option it names exists, and
no option of the parser is undocumented."""

import re
import unicodedata
from pathlib import Path

import pytest

from tmflutter.cli import build_parser

from support import ROOT

DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [ROOT / "README.md", *DOCS]
# the repository's text that a user reads: the code, its tests, notebooks, models and docs
SOURCES = [p for pattern in ("tmflutter/**/*.py", "tests/**/*.py", "benchmarks/*.py", "notebooks/*.ipynb",
                             "propeller_models/**/*", "aircraft/**/*.toml", "aircraft/**/*.py", "docs/*.md",
                             "README.md", "pyproject.toml")
           for p in ROOT.glob(pattern) if p.is_file() and p.suffix in (".py", ".ipynb", ".toml", ".md")]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
CITED = re.compile(r"docs/([\w-]+\.md)(#[\w-]+)?")


def slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = "".join(c for c in text if c in " -" or unicodedata.category(c)[0] in "LN")
    return text.replace(" ", "-")


def anchors(page: Path) -> set:
    """Every heading's anchor on a Markdown page (outside code blocks), repeats numbered."""
    out, seen, fenced = set(), {}, False
    for line in page.read_text().splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and line.startswith("#"):
            base = slug(line.lstrip("#"))
            n = seen.get(base, 0)
            out.add(base if n == 0 else f"{base}-{n}")
            seen[base] = n + 1
    return out


def test_the_slug_is_githubs():
    assert slug("G5, the reference propeller") == "g5-the-reference-propeller"
    assert slug("Frames, signs and units") == "frames-signs-and-units"
    assert slug("`tmflutter identify`") == "tmflutter-identify"
    assert slug("Δω_stab and ΔV_F") == "δωstab-and-δvf"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_relative_link_resolves(page):
    broken = []
    for target in LINK.findall(re.sub(r"```.*?```", "", page.read_text(), flags=re.S)):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(target)
        elif anchor and (file.suffix != ".md" or anchor not in anchors(file)):
            broken.append(target)
    assert broken == []


def test_every_cited_docs_section_exists():
    """A ``docs/<page>.md#<anchor>`` in the code, tests, notebooks and models names a real section."""
    broken = []
    for source in SOURCES:
        for page, anchor in CITED.findall(source.read_text()):
            target = ROOT / "docs" / page
            if not target.exists() or (anchor and anchor[1:] not in anchors(target)):
                broken.append(f"{source.relative_to(ROOT)}: docs/{page}{anchor}")
    assert broken == []


def test_no_reference_the_user_cannot_follow():
    """No section of an internal specification and no issue number: the user has the repository."""
    spec = re.compile(r"\b" + "SP" + r"EC\b")  # (spelled apart: this file is searched too)
    issue = re.compile(r"\b" + "is" + r"sues? ?#?\d+|\b" + "is" + r"sue-\d+", re.IGNORECASE)
    found = [f"{p.relative_to(ROOT)}:{i}: {line.strip()[:80]}" for p in SOURCES
             for i, line in enumerate(p.read_text().splitlines(), 1) if spec.search(line) or issue.search(line)]
    assert found == []


# ---- the command line against docs/cli.md ------------------------------------------------------

def _subparsers(parser):
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


def _options(parser) -> set:
    return {s for a in parser._actions for s in a.option_strings if s.startswith("--") and s != "--help"}


def _sections(page: Path) -> dict:
    """Heading → its lines, for the ``## `` sections of a page."""
    out, current = {}, None
    for line in page.read_text().splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            out[current] = []
        elif current is not None:
            out[current].append(line)
    return out


def _table_options(lines) -> set:
    """The options in the first column of a section's tables."""
    found = set()
    for line in lines:
        if line.startswith("|"):
            for span in re.findall(r"`([^`]+)`", re.split(r"(?<!\\)\|", line)[1]):
                found |= set(re.findall(r"(?<![\w-])(--[\w-]+)", span))
    return found


def test_cli_md_documents_every_option_of_every_command():
    parser = build_parser()
    sections = _sections(ROOT / "docs" / "cli.md")
    commands = _subparsers(parser)
    assert {f"tmflutter {c}" for c in commands} <= set(sections)
    for name, sub in commands.items():
        assert _table_options(sections[f"tmflutter {name}"]) == _options(sub), name
    assert _table_options(sections["Conventions"]) >= _options(parser)  # --version, --debug


def _commands_in(text: str):
    """(command, options) of every ``tmflutter COMMAND …`` line in code blocks and code spans."""
    blocks = re.findall(r"```.*?```", text, flags=re.S) + re.findall(r"`[^`\n]+`", text)
    for block in blocks:
        for line in block.strip("`").splitlines():
            m = re.search(r"\btmflutter\s+([a-z][\w-]*)(.*)", line)
            if m and m.group(1) not in ("COMMAND",):
                yield m.group(1), set(re.findall(r"(?<![\w-])(--[a-z][\w-]*)", m.group(2)))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_command_line_the_docs_show_exists(page):
    parser = build_parser()
    commands = _subparsers(parser)
    wrong = []
    for command, options in _commands_in(page.read_text()):
        if command not in commands:
            if not command.startswith(tuple(f"{c}" for c in ("py", "cli"))):
                wrong.append(command)
            continue
        wrong += [f"{command} {o}" for o in options - _options(commands[command]) - _options(parser)]
    assert wrong == []
