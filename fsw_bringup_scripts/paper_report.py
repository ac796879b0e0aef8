"""The paper's tables and figures reproduced side by side (``fsw-paper --output DIR``, whose
command line is fsw_bringup_scripts.paper_cli), and the beyond-the-paper analyses after them.

``reproduce`` computes the typed results (paper_tables, paper_data, paper_claims,
beyond_paper, hardware_section), draws the figures of the registries (paper_figures.FIGURES,
beyond_figures.FIGURES, hardware_section.FIGURES), writes ``report.md`` once (the paper part's
prose from paper_templates, the beyond part's from beyond_report and hardware_section) and the
JSON documents through the one writer (report_json): ``tables.json`` (complex numbers as
[re, im]), ``beyond_paper.json`` and ``hardware.json``. ``output_files()`` lists what it
writes.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from threadpoolctl import threadpool_limits

from fsw_bringup_scripts import (
    beyond_figures,
    beyond_paper,
    beyond_report,
    hardware_section,
    paper_figures,
)
from fsw_bringup_scripts import paper_templates as text
from fsw_bringup_scripts.figure_style import save
from fsw_bringup_scripts.markdown import markdown_table
from fsw_bringup_scripts.paper_claims import Claim
from fsw_bringup_scripts.paper_claims import claims as check_claims
from fsw_bringup_scripts.paper_data import figure_data
from fsw_bringup_scripts.paper_tables import PaperTables, Row, compute
from fsw_bringup_scripts.report_json import write_json
from fsw_plant import load_parameters, paper
from fsw_plant.geometry import flap_theory
from fsw_plant.parameters import SPECS, default_parameter_path

#: The documents fsw-paper writes beside its figures.
DOCUMENTS = ("report.md", "tables.json", "beyond_paper.json", "hardware.json")


def output_files() -> list[str]:
    """Every file ``reproduce`` writes, in order: the documents, then each figure."""
    return [*DOCUMENTS, *(f"{name}.png" for name in (*paper_figures.FIGURES,
                                                      *beyond_figures.FIGURES,
                                                      *hardware_section.FIGURES))]


def write_figures(out: Path, registry: dict[str, Callable[..., Figure]], data,
                  drawn: dict[str, Figure] | None = None) -> int:
    """Draw every figure of ``registry`` from ``data`` into ``out`` as PNG (each into
    ``drawn`` by its file name, if given); returns how many."""
    for name, draw in registry.items():
        fig = draw(data)
        save(fig, out / f"{name}.png")
        if drawn is not None:
            drawn[f"{name}.png"] = fig
    return len(registry)


def _fmt(z: complex | float | None) -> str:
    if z is None:
        return "-"
    z = complex(z)
    if abs(z.imag) < 1e-12:
        return f"{z.real:.4g}"
    return f"{z.real:.4g} {'+' if z.imag >= 0 else '-'} j{abs(z.imag):.4g}"


def table_markdown(rows: list[Row]) -> str:
    """Rows of Tables 3-6: paper, ours, relative error, fitted or predicted."""
    cells = []
    for row in rows:
        status = ("not compared" if not row.compared
                  else "fitted" if row.fitted else "predicted")
        note = f" ({row.note})" if row.note else ""
        cells.append([f"`{row.key}`", _fmt(row.paper), _fmt(row.ours), f"{row.error:.1%}",
                      f"{status}{note}"])
    return markdown_table(["quantity", "paper", "ours", "rel. error", ""],
                          ["---", "---:", "---:", "---:", "---"], cells)


def summary_section(rows: list[Row], claims: list[Claim]) -> str:
    """How many numbers were compared, fitted and predicted, and how many claims hold."""
    compared = [r for r in rows if r.compared]
    predicted = [r for r in compared if not r.fitted]
    return text.SUMMARY.format(
        compared=len(compared), fitted=len(compared) - len(predicted),
        predicted=len(predicted), predicted_share=len(predicted) / len(compared),
        within_2=sum(r.error <= 0.02 for r in predicted),
        within_5=sum(r.error <= 0.05 for r in predicted),
        within_10=sum(r.error <= 0.10 for r in predicted),
        not_compared=sum(not r.compared for r in rows),
        holding=sum(c.holds for c in claims), claims=len(claims))


def parameters_section() -> str:
    """The fitted parameters (from the committed parameter file) and the fixed ones."""
    doc = json.loads(default_parameter_path().read_text())
    stage_of = {name: st for st in doc["stages"] for name in st["parameters"]}
    params = doc["parameters"]
    fitted = []
    for name, st in stage_of.items():
        spec = SPECS[name]
        fitted.append([f"`{name}`", f"{params[name]['value']:.5g}", spec.unit,
                       f"[{spec.lower:g}, {spec.upper:g}]",
                       "yes" if name in st["at_bounds"] else "no", str(st["stage"]),
                       ", ".join(f"`{t}`" for t in st["targets"])])
    fixed = [[f"`{name}`", f"{params[name]['value']:g}", SPECS[name].unit, why]
             for name, why in text.FIXED_REASONS.items()]
    return text.PARAMETERS.format(
        fitted_table=markdown_table(
            ["parameter", "value", "unit", "bounds", "on a bound", "stage", "fitted to"],
            ["---", "---:", "---", "---", "---", "---", "---"], fitted),
        fixed_table=markdown_table(["parameter", "value", "unit", "why"],
                                   ["---", "---:", "---", "---"], fixed))


def elastic_section(result: PaperTables) -> str:
    """Why Table 5's elastic gains are printed in another unit, with the evidence."""
    ratios = result.elastic_gain_ratios
    ev = result.analyses.elastic_gains
    mags = np.abs(np.array(list(ratios.values())))
    roots = ev.printed_gains_roots
    slow_paper = paper.TABLE5["canard"]["eigenvalues"][2].real
    return text.ELASTIC.format(
        ratios=", ".join(f"{k} {v:.0f}" for k, v in ratios.items()),
        spread=float(np.max(np.abs(mags / ev.scale - 1.0))), ev=ev, zq=ev.zt_over_q,
        t4v=paper.TABLE4["flexible"]["eigenvectors"], roots=roots,
        fast_paper=paper.TABLE5["canard"]["eigenvalues"][1].real, slow_paper=slow_paper,
        scaled_error=abs(roots["scaled"]["slow"] / slow_paper - 1),
        printed_error=abs(roots["printed"]["slow"] / slow_paper - 1))


def claims_section(claims: list[Claim]) -> str:
    """The table of the paper's claims about its figures."""
    rows = [[c.figure, c.claim, c.reading or "-", "yes" if c.holds else "no", c.evidence]
            for c in claims]
    return "\n".join([text.CLAIMS, markdown_table(
        ["figure", "claim", "reading", "holds", "evidence"], ["---"] * 5, rows), ""])


def model_section(result: PaperTables, tau_n: float) -> str:
    """The physical readings of the paper's numbers the model adopts."""
    a = result.analyses
    params = json.loads(default_parameter_path().read_text())["parameters"]
    return text.MODEL.format(
        a=a, fl=a.flaperon, flap=flap_theory(params["flaperon_chord_ratio"]["value"]),
        sin_alpha0=math.sin(math.radians(a.trim_alpha_deg["rigid"])), tau_n=tau_n)


def contradictions_section(result: PaperTables) -> str:
    """Where the paper contradicts itself, with the arithmetic."""
    u = result.analyses.u0_gains
    r = u.ratios
    ratio_rows = "\n".join(f"| {s} | {r[s]['paper']:.3f} | {r[s]['ours']:.3f} |"
                           for s in ("u0", "alpha", "theta", "q", "theta_c"))
    return text.CONTRADICTIONS.format(
        ratio_rows=ratio_rows, t3u0=paper.TABLE3["gains"]["u0"], u=u,
        scale=result.analyses.elastic_gains.scale,
        flaperon_u0=result.values.table5["flaperon"]["gains"]["flaperon"]["u0"])


def pickup_section(result: PaperTables) -> str:
    """Table 4's flexible-implementation real roots and their n_z pickup."""
    rows = {r.key: r for r in result.rows}
    pk = result.analyses.pickup
    return text.PICKUP.format(
        fast=rows["table4.flexible.eigenvalues.fast"],
        slow=rows["table4.flexible.eigenvalues.slow"],
        bending=rows["table4.flexible.eigenvalues.bending"],
        t4=paper.TABLE4["flexible"]["eigenvalues"], pickup_g=-pk.pickup, pk=pk)


def paper_markdown(result: PaperTables, claims: list[Claim], tau_n: float) -> str:
    """The paper part of report.md."""
    sections = [text.TITLE, text.INTRO, summary_section(result.rows, claims),
                parameters_section()]
    for number, title in text.TABLE_TITLES.items():
        subset = [r for r in result.rows if r.key.startswith(f"table{number}.")]
        sections.append(text.TABLE_SECTION.format(title=title, table=table_markdown(subset)))
        if number == "5":
            sections.append(elastic_section(result))
    sections += [claims_section(claims), model_section(result, tau_n),
                 contradictions_section(result), pickup_section(result), text.GUST]
    return "\n".join(sections) + "\n"


def tables_document(result: PaperTables, claims: list[Claim]) -> dict:
    """tables.json: our tables, the claims, the fit's targets, the comparison, the analyses."""
    return {**{name: getattr(result.values, name)
               for name in ("table3", "table4", "table5", "table6")},
            "claims": claims, "fitted": result.fitted,
            "comparison": [{"key": r.key, "paper": r.paper, "ours": r.ours,
                            "relative_error": r.error, "fitted": r.fitted,
                            "compared": r.compared, "note": r.note} for r in result.rows],
            "elastic_gain_ratios": result.elastic_gain_ratios, "analyses": result.analyses}


def reproduce(out: Path, progress: Callable[[str], object] = print,
              figures: dict[str, Figure] | None = None) -> dict:
    """Compute everything and write it into ``out``; returns the tables.json document.
    ``figures``, if given, receives every figure drawn (file name -> Figure), to inspect.

    BLAS runs single-threaded meanwhile: every matrix here is small, and threads only add
    synchronization (on a busy 2-core machine a 9x9 expm took 12 ms with two, 12 us with one).
    """
    with threadpool_limits(limits=1, user_api="blas"):
        return _reproduce(out, progress, figures)


def _reproduce(out: Path, progress: Callable[[str], object],
               figures: dict[str, Figure] | None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    progress("tables 3-6 ...")
    result = compute()
    progress(f"figures 1-15 ... ({time.perf_counter() - t0:.1f} s)")
    data = figure_data(result)
    claims = check_claims(data)
    count = write_figures(out, paper_figures.FIGURES, data, figures)
    progress("beyond the paper: margins, limits, boundaries, structural-mode designs ...")
    beyond = beyond_paper.compute(progress)
    count += write_figures(out, beyond_figures.FIGURES, beyond, figures)
    progress("beyond the paper: the designs on hardware (x29) ...")
    hardware = hardware_section.compute(progress)
    count += write_figures(out, hardware_section.FIGURES, hardware, figures)
    report = paper_markdown(result, claims, load_parameters().stick_time_constant)
    (out / "report.md").write_text(report + "\n" + beyond_report.markdown(beyond) + "\n"
                                   + hardware_section.markdown(hardware) + "\n")
    write_json(out / "beyond_paper.json", beyond_paper.document(beyond))
    write_json(out / "hardware.json", hardware_section.document(hardware))
    write_json(out / "tables.json", tables_document(result, claims))
    progress(f"wrote {', '.join(DOCUMENTS)} and {count} figures into {out} in "
             f"{time.perf_counter() - t0:.1f} s")
    return json.loads((out / "tables.json").read_text())
