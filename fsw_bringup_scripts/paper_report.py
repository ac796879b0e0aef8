"""``fsw-paper --output DIR``: the paper's tables and figures reproduced side by side.

Writes ``report.md`` (every table: paper, ours, relative error, fitted or predicted; every
figure's claim and whether ours shows it), ``tables.json`` (machine-readable; complex numbers
as [re, im]) and ``fig01.png`` ... ``fig15.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.paper_tables import Row, compute
from fsw_plant.aircraft import DataFileError

ELASTIC_NOTE = """\
**Table 5's elastic gains.** Every Z_T and Z_T_dot gain the paper prints is smaller than ours
by one common factor: ours / paper = {ratios}. The eight ratios agree to within
{spread:.0%} of their geometric mean ({mean:.0f}), across three designs and both surfaces,
while every other gain of Table 5 agrees within about 1-35 %. Table 4's eigenvectors use the
same Z_T and agree with ours (bending mode: |Z_T| {zt_ours:.3f} ours vs 0.017 paper, so Z_T is
the tip deflection over the semispan in both). The printed elastic gains are therefore per
unit of a different elastic coordinate, larger than Z_T by about {mean:.0f}x (no single
Table 1 constant gives that factor; the semispan in inches, 156, is the nearest candidate
and falls short by a factor of {short:.1f}). The canard-only Z_T_dot gain is also printed with
the opposite sign of the combined design's canard Z_T_dot gain and of ours; we read it as a
sign misprint. These gains are reported but not used for fitting or tests.
"""

NOTES = """\
**Misprints and modelling choices.**
- Table 3's pitch-rate gain is printed -3.144; it is -0.3144 (DESIGN.md).
- Eq. (3) is used with the stable sign, d(delta_s)/dt = -delta_s/tau_n + v; tau_n is fitted
  (Table 3's stick gain) to {tau:.3f} s.
- Table 5's flaperon-only u0 gain is printed -3.84e-1; ours is -3.87e-2: a factor 10,
  read as an exponent misprint (every neighbouring u0 gain is of order 1e-2).
- The u0 and theta gains of Table 3 cannot be matched by any physical u0 row: fitting them
  needs a positive speed damping and a lift-tilt term 600 times the weight. Our strip-theory
  u0 row (drag, induced drag, gravity) gives u0 gains near 0.019, which agrees with Table 5's
  canard-only value (0.0177) instead; Table 3's u0 gain (0.007) and theta gains (-0.009)
  do not hold, and nor does the u0 component of the eigenvectors (which follows u0).
- Table 4's flexible-implementation real roots differ by 18-20 % (ours -15.96 and -6.58,
  paper -13.56 and -8.24): the rigid design's output feedback couples less with the bending
  mode in our model. The pilot station, the only free parameter that enters there, moves
  these roots by less than 2 %; no fitted parameter was tuned to them.
- The sharp 8.73 ft/s gust is an impulse of gust velocity: the paper calls it "impulsive".
  We apply it as an initial condition x(0+) = B_gust * (8.73 ft/s * 1 s), i.e. a 1 s-long
  8.73 ft/s gust compressed into an impulse (the response to a unit-area impulse scaled by
  8.73 ft/s*s). The time histories' shape is independent of that choice; their amplitude
  scales with the assumed area.
"""


def _fmt(z: complex | float | None) -> str:
    if z is None:
        return "-"
    z = complex(z)
    if abs(z.imag) < 1e-12:
        return f"{z.real:.4g}"
    return f"{z.real:.4g} {'+' if z.imag >= 0 else '-'} j{abs(z.imag):.4g}"


def table_markdown(rows: list[Row]) -> str:
    lines = ["| quantity | paper | ours | rel. error | |", "|---|---:|---:|---:|---|"]
    for row in rows:
        status = "fitted" if row.fitted else "predicted"
        note = f" ({row.note})" if row.note else ""
        lines.append(f"| `{row.key}` | {_fmt(row.paper)} | {_fmt(row.ours)} | "
                     f"{row.error:.1%} | {status}{note} |")
    return "\n".join(lines)


def _jsonable(value):
    if isinstance(value, complex | np.complexfloating):
        return [float(value.real), float(value.imag)]
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.floating):
        return float(value)
    return value


def elastic_note(result: dict) -> str:
    ratios = result["elastic_gain_ratios"]
    mags = np.abs(np.array(list(ratios.values())))
    mean = float(np.exp(np.mean(np.log(mags))))
    spread = float(np.max(np.abs(mags / mean - 1.0)))
    zt = result["values"]["table4"]["flexible"]["eigenvectors"][2]["Z_T"]
    text = ", ".join(f"{k} {v:.0f}" for k, v in ratios.items())
    return ELASTIC_NOTE.format(ratios=text, spread=spread, mean=mean, zt_ours=zt,
                               short=mean / 156.0)


def write_report(out: Path, result: dict, claims: list[dict], tau_n: float) -> None:
    rows: list[Row] = result["rows"]
    sections = [
        "# Gilbert, Schmidt & Weisshaar (1984), reproduced\n",
        "Relative error = |ours - paper| / |paper|. *fitted*: a target of the committed fit "
        "(`fsw-fit`); *predicted*: everything else.\n",
    ]
    for number, title in (("3", "Table 3: rigid-body gains and eigenvalues (1000 ft/s, "
                                "rho = 25, canard)"),
                          ("4", "Table 4: eigenvalues and eigenvector magnitudes"),
                          ("5", "Table 5: flexible-aircraft designs"),
                          ("6", "Table 6: RMS surface activity (rad), V = 0.061 (rad/s)^2")):
        subset = [r for r in rows if r.key.startswith(f"table{number}.")]
        sections.append(f"## {title}\n\n{table_markdown(subset)}\n")
        if number == "5":
            sections.append(elastic_note(result))
    sections.append("## Figures: the paper's claims\n")
    sections.append("| figure | claim | holds | evidence |\n|---|---|---|---|")
    for c in claims:
        sections.append(f"| {c['figure']} | {c['claim']} | {'yes' if c['holds'] else 'no'} | "
                        f"{c['evidence']} |")
    sections.append("")
    sections.append(NOTES.format(tau=tau_n))
    (out / "report.md").write_text("\n".join(sections) + "\n")


def write_tables_json(out: Path, result: dict, claims: list[dict]) -> None:
    doc = dict(result["values"])
    doc["claims"] = claims
    doc["fitted"] = result["fitted"]
    doc["comparison"] = [
        {"key": r.key, "paper": r.paper, "ours": r.ours, "relative_error": r.error,
         "fitted": r.fitted, "note": r.note} for r in result["rows"]]
    doc["elastic_gain_ratios"] = result["elastic_gain_ratios"]
    (out / "tables.json").write_text(json.dumps(_jsonable(doc), indent=1) + "\n")


def reproduce(out: Path, progress=print) -> dict:
    """Compute everything and write it into ``out``; returns the tables.json document."""
    from fsw_bringup_scripts import beyond_paper, paper_figures
    from fsw_plant import load_parameters

    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    progress("tables 3-6 ...")
    result = compute()
    progress(f"figures 1-15 ... ({time.perf_counter() - t0:.1f} s)")
    claims = paper_figures.make_all(out, result, progress=progress)
    tau_n = load_parameters().stick_time_constant
    write_report(out, result, claims, tau_n)
    beyond_paper.append_to_report(out, progress)
    write_tables_json(out, result, claims)
    progress(f"wrote {out}/report.md, tables.json, fig01-fig15.png "
             f"in {time.perf_counter() - t0:.1f} s")
    return json.loads((out / "tables.json").read_text())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="fsw-paper", description=__doc__.split("\n")[0])
    parser.add_argument("--output", type=Path, required=True, help="directory to write into")
    args = parser.parse_args(argv)
    try:
        args.output.mkdir(parents=True, exist_ok=True)
        probe = args.output / ".fsw-paper-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        print(f"fsw-paper: cannot write to {args.output}: {err.strerror}", file=sys.stderr)
        return 2
    try:
        doc = reproduce(args.output)
    except DataFileError as err:
        print(f"fsw-paper: {err}", file=sys.stderr)
        return 1
    failed = [c for c in doc["claims"] if not c["holds"]]
    print(f"{len(doc['claims']) - len(failed)} of {len(doc['claims'])} figure claims hold"
          + (": not " + "; ".join(c["figure"] for c in failed) if failed else ""))
    return 0
