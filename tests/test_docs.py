"""The documentation: tables generated from the code are current, the README stays short and
its example runs, every link resolves, and nothing cites a document outside the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("rclpy")  # the SAS, gust and scheduler spec tables live in node modules

from fsw_bringup_scripts.contract_docs import TABLES, stale_tables

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SHIPPED = [p for p in ROOT.rglob("*") if p.is_file() and p.suffix in (".py", ".md", ".sh", ".toml")
           and not any(part.startswith(".venv") or part in ("build", "out", ".git")
                       or part.endswith(".egg-info") for part in p.relative_to(ROOT).parts)]


def test_generated_tables_are_current():
    assert stale_tables() == [], "run: python -m fsw_bringup_scripts.contract_docs --write"
    assert len(TABLES) == 5


def test_readme_is_short_and_links_resolve():
    text = README.read_text()
    assert len(text.splitlines()) <= 150
    documents = [README, *sorted((ROOT / "docs").glob("*.md"))]
    linked = set()
    for doc in documents:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if target.startswith("http"):
                continue
            path = (doc.parent / target).resolve()
            assert path.exists(), f"{doc.name} links to missing {target}"
            linked.add(path)
    assert {p.resolve() for p in (ROOT / "docs").glob("*.md")} <= linked, "a doc nobody links"


def test_readme_example_runs():
    block = re.search(r"```python\n(.*?)```", README.read_text(), re.DOTALL).group(1)
    namespace: dict = {}
    exec(compile(block, "README example", "exec"), namespace)
    assert namespace["run"].departed == "" and len(namespace["run"].x) == 1001


def test_nothing_cites_a_document_outside_the_repository():
    outside = re.compile(r"DESIGN\.md|\.\./shared|shared/paper|DEVELOPERS\.md")
    citing = [str(p.relative_to(ROOT)) for p in SHIPPED
              if p.name != "test_docs.py" and outside.search(p.read_text())]
    assert citing == []
