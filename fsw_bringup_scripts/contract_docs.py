"""The docs' topic and parameter tables, generated from the code's contract and spec tables.

    python -m fsw_bringup_scripts.contract_docs          # check: exit 1 if a table is stale
    python -m fsw_bringup_scripts.contract_docs --write  # rewrite the tables in docs/

Each generated table sits in its document between ``<!-- generated: NAME -->`` and
``<!-- end generated -->``; ``tests/test_docs.py`` fails when one differs from the code.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"
END = "<!-- end generated -->"


def topics_table() -> str:
    """The contract's topics and the reload service as a Markdown table."""
    from fsw_plant.contract import topics
    from fsw_sas.scheduler_params import NODE_NAME

    rows = ["| name | type | from -> to | content |", "|---|---|---|---|"]
    rows += [f"| `{t.name}` | `{t.type_name}` | {t.route} | {t.content} |" for t in topics.TOPICS]
    reload = topics.service_name(NODE_NAME, topics.RELOAD_SERVICE)
    rows.append(f"| `{reload}` | `std_srvs/srv/Trigger` | "
                "any -> scheduler | synthesize/interpolate the gains at the scheduler's velocity "
                "and push them into the SAS |")
    return "\n".join(rows)


def _specs(node: str):
    if node == "fsw_plant":
        from fsw_plant.plant_params import SPECS
        return SPECS
    if node == "fsw_sas":
        from fsw_sas.sas_params import SPECS
        return SPECS
    if node == "fsw_gust":
        from fsw_gust.gust_params import SPECS
        return SPECS
    from fsw_sas.scheduler_params import SPECS
    return SPECS


def parameters_table(node: str) -> Callable[[], str]:
    def table() -> str:
        from fsw_plant.contract.param_spec import markdown_table
        return markdown_table(_specs(node))
    return table


TABLES: dict[str, tuple[str, Callable[[], str]]] = {
    "topics": ("protocol.md", topics_table),
    **{f"parameters {node}": ("parameters.md", parameters_table(node))
       for node in ("fsw_plant", "fsw_sas", "fsw_gust", "fsw_gain_scheduler")},
}


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- generated: {re.escape(name)} -->\n).*?({re.escape(END)})",
                      re.DOTALL)


def stale_tables(write: bool = False,
                 tables: dict[str, tuple[str, Callable[[], str]]] | None = None) -> list[str]:
    """The names of the tables (default TABLES) whose text in docs/ differs from the code
    (rewritten with ``write``); a document without a table's markers counts as stale."""
    stale = []
    for name, (document, make) in (TABLES if tables is None else tables).items():
        path = DOCS / document
        text = path.read_text()
        pattern = _pattern(name)
        if not pattern.search(text):
            stale.append(f"{name} (no markers in docs/{document})")
            continue
        table = make()
        fresh = pattern.sub(lambda m, table=table: m.group(1) + table + "\n" + m.group(2), text)
        if fresh != text:
            stale.append(name)
            if write:
                path.write_text(fresh)
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="contract_docs", description=__doc__.split("\n")[0])
    parser.add_argument("--write", action="store_true", help="rewrite the stale tables")
    args = parser.parse_args(argv)
    stale = stale_tables(write=args.write)
    for name in stale:
        print(f"{'rewrote' if args.write else 'stale'}: {name}", file=sys.stderr)
    return 1 if stale and not args.write else 0


if __name__ == "__main__":
    raise SystemExit(main())
