"""The docs stand alone: every link of docs/ and the READMEs stays inside the repository and
finds its file and heading, no text refers to material outside it, and the language
reference's examples run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from test_docs_commands import _blocks, _commands, _run

REPO = Path(__file__).resolve().parents[1]
DOCS = sorted((REPO / "docs").glob("*.md")) + [REPO / "README.md",
                                                REPO / "examples" / "README.md",
                                                REPO / "mln_files" / "README.md"]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, blanks to '-'."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = FENCE.sub("", path.read_text())
    return {_slug(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", text, re.M)}


def _links(path: Path) -> list[str]:
    return LINK.findall(FENCE.sub("", path.read_text()))


def test_the_docs_have_links_to_check():
    assert sum(len(_links(p)) for p in DOCS) >= 20


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_every_link_stays_in_the_repository_and_resolves(doc):
    for target in _links(doc):
        assert not re.match(r"[a-z]+://", target), f"{doc.name}: external link {target}"
        path, _, anchor = target.partition("#")
        resolved = (doc.parent / path).resolve() if path else doc.resolve()
        assert resolved.is_relative_to(REPO), f"{doc.name}: {target} leaves the repository"
        assert resolved.exists(), f"{doc.name}: {target} does not exist"
        if anchor and resolved.suffix == ".md":
            assert anchor in _anchors(resolved), f"{doc.name}: no heading #{anchor} in {path}"


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_no_text_refers_outside_the_repository(doc):
    text = doc.read_text()
    assert "../shared" not in text and "shared/docs" not in text
    assert not re.search(r"\bspec(ification)? [a-h]\.\d", text), doc.name
    assert "alchemy-language.md" not in text


def test_help_texts_and_grammar_cite_nothing_outside():
    for path in [REPO / "hmlv" / "cli.py", *sorted((REPO / "hmlv").rglob("*.lark"))]:
        text = path.read_text()
        assert "../shared" not in text and not re.search(r"\bspec [a-h]\.\d", text), path.name


def test_language_reference_examples_run(tmp_path):
    reference = REPO / "docs" / "language-reference.md"
    ran = 0
    for info, body in _blocks(reference.read_text()):
        if info.startswith("text file="):
            (tmp_path / info.split("=", 1)[1]).write_text(body)
        elif info == "sh test":
            for command in _commands(body):
                _run(command, tmp_path)
                ran += 1
    assert ran >= 5
    # the clauses the reference quotes are the ones hmlv prints
    decl = _run("hmlv check decl.mln -e decl.db", tmp_path).stdout
    for clause in ("0.3  HasAge(a1,20)", "0.3  HasAge(a1,22)",
                   "1  Friends(a1,a2) v !isReturnValueOfBestFriend(a2,a1)"):
        assert clause in decl
    family = _run("hmlv check family.mln -e family.db", tmp_path).stdout
    assert "10  Friends(a1,a2) v !Friends(a2,a1)." in family
