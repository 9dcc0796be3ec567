"""The project stands alone: no tracked file cites material a clone does not have (the
``../`` + ``shared`` folder beside the checkout, its notes, or numbered "errata" items), and every
citation of the project's own account (``docs/<name>.md §N``) names a section that exists.

The checks read ``git ls-files`` (this file aside: it spells out the patterns); each is shown to
fail on a planted citation."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

#: what a clone does not have; built from pieces so that this file does not match itself
FORBIDDEN = [re.compile(p, re.IGNORECASE) for p in (
    r"\.\./" + "shared",
    "shared" + r"/notes",
    "errata" + r"\s+items?\s+\d",
    r"\(" + "errata" + r"\s+\d",
    "jsbsim" + r"-facts\.md",
    "paper" + r"-errata\.md",
)]
CITATION = re.compile(r"docs/([\w-]+\.md) §(\d+)")
ANCHOR = re.compile(r'<a id="(?:pd|jb)-(\d+)"></a>')


def tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, check=True, capture_output=True).stdout
    paths = [REPO / p for p in out.decode().split("\0") if p]
    # this file names the patterns it looks for
    return [p for p in paths if p.is_file() and p.name != Path(__file__).name and p.suffix in {
        ".py", ".md", ".toml", ".txt", ".xml", ".sh", ".cfg", ".ini", ".json", ".yml", ".yaml"}]


def forbidden_citations(text: str) -> list[str]:
    return [m.group(0) for rx in FORBIDDEN for m in rx.finditer(text)]


def dangling_citations(text: str, docs: dict[str, set[int]]) -> list[str]:
    return [m.group(0) for m in CITATION.finditer(text)
            if int(m.group(2)) not in docs.get(m.group(1), set())]


def doc_sections() -> dict[str, set[int]]:
    return {p.name: {int(n) for n in ANCHOR.findall(p.read_text())} for p in (REPO / "docs").glob("*.md")}


def test_no_tracked_file_cites_outside_material():
    hits = {str(p.relative_to(REPO)): h for p in tracked_text_files()
            if (h := forbidden_citations(p.read_text(errors="replace")))}
    assert hits == {}


def test_every_docs_citation_names_an_existing_section():
    docs = doc_sections()
    assert {"paper-departures.md", "jsbsim-behaviour.md"} <= set(docs)
    assert docs["paper-departures.md"] == set(range(1, 12))
    hits = {str(p.relative_to(REPO)): h for p in tracked_text_files()
            if (h := dangling_citations(p.read_text(errors="replace"), docs))}
    assert hits == {}


def test_checks_fail_on_planted_citations():
    planted = ("see ../" + "shared" + "/notes/x.md; Errata" + " item 3; (errata" + " 6); "
               "jsbsim" + "-facts.md")
    assert len(forbidden_citations(planted)) >= 4
    docs = doc_sections()
    assert dangling_citations("docs/paper-departures.md §99 and docs/nowhere.md §1", docs) == [
        "docs/paper-departures.md §99", "docs/nowhere.md §1"]
    assert dangling_citations("docs/paper-departures.md §1", docs) == []
