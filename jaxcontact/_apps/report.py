"""The reproduction report: `report.md` (figures linked) and a self-contained `report.html` (figures
embedded), written from a [`Reproduction`][jaxcontact.Reproduction] by `jaxcontact reproduce`."""

import base64
import html
import pathlib

from .._util.files import write_atomic

_INTRO = (
    "This report reproduces the results of E. Alizadeh, F. Bertrand and J. Chaouki, *Development of a "
    "granular normal contact force model based on a non-Newtonian liquid filled dashpot*, Powder "
    "Technology 237 (2013) 202-212, from the paper's Tables 1-3 only. For each figure it gives the paper's "
    "claim, the numbers jaxcontact measured that test it, and a verdict. Every curve is computed from the "
    "paper's fitted parameters: none is a measurement. The paper's experimental points are not printed "
    "in it, so no figure here shows them."
)


def _verdict_counts(checks) -> str:
    counts = {}
    for c in checks:
        counts[c.verdict] = counts.get(c.verdict, 0) + 1
    return ", ".join(f"{n} {v}" for v, n in counts.items())


def _markdown(result, stand_ins) -> str:
    lines = [
        "# Reproduction of Alizadeh, Bertrand & Chaouki (2013)",
        "",
        _INTRO,
        "",
        f"Verdicts: {_verdict_counts(result.checks)}. Computed in {result.seconds:.0f} s by "
        "`jaxcontact reproduce` (float64, SI units).",
        "",
        "## Assumptions (what the paper does not give)",
        "",
    ]
    lines += [f"- {a}" for a in result.assumptions]
    lines += ["", "| figure | claim | verdict |", "|---|---|---|"]
    lines += [f"| {c.figure} | {c.claim} | **{c.verdict}** |" for c in result.checks]
    for c in result.checks:
        lines += ["", f"## {c.figure}: {c.title}", "", f"![{c.figure}]({c.files[0]})", ""]
        lines += [f"**Paper's claim.** {c.claim}", "", "| measured | value |", "|---|---|"]
        lines += [f"| {what} | {value} |" for what, value in c.measured]
        lines += ["", f"**Verdict: {c.verdict}.** {c.why}", ""]
        if c.assumptions:
            lines += [f"*Depends on assumptions:* {c.assumptions}", ""]
        lines += [f"Data: [`{c.files[1]}`]({c.files[1]})."]
    lines += [
        "",
        "## The KK and TS stand-ins",
        "",
        "Calibrated with `jaxcontact.calibrate_batch` (Levenberg-Marquardt) to our model's restitution.",
        "",
        "| model | fitted to | damping | converged | RMS of e |",
        "|---|---|---|---|---|",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in stand_ins]
    return "\n".join(lines) + "\n"


def _html(result, stand_ins) -> str:
    e = html.escape
    css = (
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
        "line-height:1.45}"
        "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;"
        "text-align:left;vertical-align:top}img{max-width:100%}.agrees{color:#176a1a}.differs{color:#a4481a}"
        ".cannot{color:#555}"
    )
    out = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>jaxcontact reproduction</title>"
        f"<style>{css}</style></head><body>",
        "<h1>Reproduction of Alizadeh, Bertrand &amp; Chaouki (2013)</h1>",
        f"<p>{e(_INTRO).replace('*Development', '<i>Development').replace('dashpot*', 'dashpot</i>')}</p>",
        f"<p>Verdicts: {e(_verdict_counts(result.checks))}. Computed in {result.seconds:.0f} s by "
        "<code>jaxcontact reproduce</code> (float64, SI units).</p>",
        "<h2>Assumptions (what the paper does not give)</h2><ul>",
    ]
    out += [f"<li>{e(a)}</li>" for a in result.assumptions]
    out += ["</ul><table><tr><th>figure</th><th>claim</th><th>verdict</th></tr>"]
    out += [
        f"<tr><td>{e(c.figure)}</td><td>{e(c.claim)}</td><td class='{c.verdict.split()[0]}'>"
        f"<b>{e(c.verdict)}</b></td></tr>"
        for c in result.checks
    ]
    out += ["</table>"]
    for c in result.checks:
        png = base64.b64encode((result.out / c.files[0]).read_bytes()).decode("ascii")
        out += [
            f"<h2>{e(c.figure)}: {e(c.title)}</h2>",
            f"<img alt='{e(c.figure)}' src='data:image/png;base64,{png}'>",
            f"<p><b>Paper's claim.</b> {e(c.claim)}</p>",
            "<table><tr><th>measured</th><th>value</th></tr>",
        ]
        out += [f"<tr><td>{e(w)}</td><td>{e(v)}</td></tr>" for w, v in c.measured]
        out += [
            "</table>",
            f"<p class='{c.verdict.split()[0]}'><b>Verdict: {e(c.verdict)}.</b> {e(c.why)}</p>",
        ]
        if c.assumptions:
            out += [f"<p><i>Depends on assumptions:</i> {e(c.assumptions)}</p>"]
        out += [f"<p>Data: <code>{e(c.files[1])}</code></p>"]
    out += [
        "<h2>The KK and TS stand-ins</h2><p>Calibrated with <code>jaxcontact.calibrate_batch</code> "
        "(Levenberg-Marquardt) to our model's restitution.</p>",
        "<table><tr><th>model</th><th>fitted to</th><th>damping</th><th>converged</th><th>RMS of e</th></tr>",
    ]
    out += ["<tr>" + "".join(f"<td>{e(x)}</td>" for x in row) + "</tr>" for row in stand_ins]
    out += ["</table></body></html>"]
    return "\n".join(out) + "\n"


def write_reports(result, stand_ins) -> tuple[pathlib.Path, pathlib.Path]:
    """Write `report.md` and `report.html` into `result.out`.

    **Arguments:**

    - `result`: a [`Reproduction`][jaxcontact.Reproduction].
    - `stand_ins`: the rows of the stand-in table (model, dataset, damping, converged, RMS), as text.

    **Returns:**

    The two paths.
    """
    md, page = result.out / "report.md", result.out / "report.html"
    write_atomic(md, lambda f: f.write(_markdown(result, stand_ins)))
    write_atomic(page, lambda f: f.write(_html(result, stand_ins)))
    return md, page
