"""Results that show themselves in a notebook: the HTML behind their ``_repr_html_``.

Each result class has a one-line ``_repr_html_`` that calls its renderer here: a compact table
of the parameters, the seed and the key numbers, and, where a curve says more, a small inline
plot (a PNG drawn by matplotlib, base64 in an ``<img>``): x(t) of a trajectory or an ensemble,
the survival curve S(t) of an unjamming study, the growth of <|zeta|>(t) on the ring. Every
text is escaped (:func:`esc`): a parameter holding markup prints as text, never as markup.

This is a core module: it reads the results' attributes and never imports a model.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from . import colours as _colours

#: the colours of the package's figures (simulation, theory)
SIM, THEORY = _colours.A, _colours.THEORY  # the simulation drawn in the A colour
_STYLE = ("font-family: system-ui, sans-serif; font-size: 13px; display: flex; gap: 14px; "
          "align-items: flex-start; flex-wrap: wrap; margin: 2px 0 10px")
_TABLE = "border-collapse: collapse; font-size: 13px; font-variant-numeric: tabular-nums"
_TH = "text-align: left; padding: 1px 10px 1px 0; color: #5d6d7e; font-weight: normal"
_TD = "text-align: left; padding: 1px 10px 1px 0; max-width: 40em"


# ---- pieces ---------------------------------------------------------------------------------
def esc(value: Any) -> str:
    """Text for HTML: ``<``, ``>``, ``&`` and quotes escaped."""
    return html.escape(str(value), quote=True)


def num(value: Any, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant figures; '–' for None and NaN."""
    if value is None:
        return "\u2013"
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, int | np.integer):
        return str(int(value))
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(v):
        return "\u2013"
    return f"{v:.{digits}g}"


def pm(value: Any, err: Any, digits: int = 4) -> str:
    """``value ± err`` (just the value when the error is missing)."""
    if err is None or (isinstance(err, float) and math.isnan(err)):
        return num(value, digits)
    return f"{num(value, digits)} \u00b1 {num(err, 2)}"


def table(rows: Iterable[tuple[str, Any]]) -> str:
    """A two-column table of (name, value), both escaped."""
    body = "".join(f'<tr><th style="{_TH}">{esc(k)}</th><td style="{_TD}">{esc(v)}</td></tr>'
                   for k, v in rows)
    return f'<table style="{_TABLE}">{body}</table>'


def grid(header: Sequence[str], rows: Iterable[Sequence[Any]], limit: int = 12) -> str:
    """A table with a header row (at most ``limit`` rows shown, and how many were left out)."""
    rows = list(rows)
    head = "".join(f'<th style="{_TH}">{esc(h)}</th>' for h in header)
    body = "".join("<tr>" + "".join(f'<td style="{_TD}">{esc(c)}</td>' for c in r) + "</tr>"
                   for r in rows[:limit])
    more = (f'<tr><td colspan="{len(header)}" style="{_TD}; color: #5d6d7e">\u2026 '
            f"{len(rows) - limit} more rows</td></tr>") if len(rows) > limit else ""
    return f'<table style="{_TABLE}"><tr>{head}</tr>{body}{more}</table>'


def plot(curves: Sequence[tuple[Any, Any, str]], *, xlabel: str, ylabel: str,
         logx: bool = False, logy: bool = False, band: tuple[Any, Any, Any] | None = None,
         step: bool = False, ylim: tuple[float, float] | None = None,
         size: tuple[float, float] = (3.6, 2.0)) -> str:
    """A small plot as an inline ``<img>`` (PNG, base64): ``curves`` are (x, y, label), the
    first in the simulation's colour, the others the theory's (dashed); ``band`` is
    (x, lo, hi), shaded; ``step`` draws steps (a survival curve)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=80)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if band is not None:
        bx, lo, hi = (np.asarray(v, dtype=float) for v in band)
        ax.fill_between(bx, lo, hi, color=SIM, alpha=0.2, lw=0, step="post" if step else None)
    for i, (x, y, label) in enumerate(curves):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if logx:
            keep = x > 0
            x, y = x[keep], y[keep]
        style = {"color": SIM, "lw": 1.4} if i == 0 else {"color": THEORY, "lw": 1, "ls": "--"}
        (ax.step if step else ax.plot)(x, y, label=label, **style, **(
            {"where": "post"} if step else {}))
    ax.set(xlabel=xlabel, ylabel=ylabel, xscale="log" if logx else "linear",
           yscale="log" if logy else "linear")
    if ylim is not None:
        ax.set_ylim(*ylim)
    if len(curves) > 1:
        ax.legend(fontsize=7, frameon=False)
    ax.tick_params(labelsize=7)
    ax.xaxis.label.set_size(8)
    ax.yaxis.label.set_size(8)
    fig.tight_layout(pad=0.3)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="{esc(ylabel)} against {esc(xlabel)}" src="data:image/png;base64,{data}">'


def card(title: str, rows: Iterable[tuple[str, Any]], figure: str = "", extra: str = "") -> str:
    """A result: its title, its table, its plot beside it, and anything below."""
    return (f'<div class="schelling-result" style="{_STYLE}"><div><strong>{esc(title)}'
            f"</strong>{table(rows)}{extra}</div>{figure}</div>")


def short_repr(obj: Any, fields: Sequence[str]) -> str:
    """``Name(a=1, b=2)`` over a few scalar fields: a plain repr that stays short."""
    parts = [f"{f}={getattr(obj, f)!r}" for f in fields]
    return f"{type(obj).__name__}({', '.join(parts)})"


def _seed(value: Any) -> str:
    return "none (deterministic)" if value is None else str(value)


def _params(attrs: dict[str, Any]) -> dict[str, Any]:
    raw = attrs.get("parameters", "{}")
    try:
        out = json.loads(raw) if isinstance(raw, str) else dict(raw)
    except ValueError:
        return {"parameters": raw}
    return out if isinstance(out, dict) else {"parameters": raw}


# ---- the results ----------------------------------------------------------------------------
def trajectory_html(tr: Any) -> str:
    """A mean-field trajectory of Model A (eq. 2): its outcome, x_inf, R and x(t)."""
    model = tr.model
    rows = [("K, T", f"{model.K}, {model.T}"), ("rho", num(tr.rho)),
            ("seed", _seed(None)), ("method", tr.method), ("outcome", tr.outcome),
            ("x_inf", num(tr.x_inf)), ("t_settle", num(tr.t_settle)), ("t_end", num(tr.t_end)),
            ("R (eq. 3)", num(tr.R) if math.isfinite(tr.t_settle) else "\u2013 (not settled)"),
            ("records", len(tr.t))]
    fig = plot([(tr.t, tr.x, "x(t)")], xlabel="t", ylabel="x", logx=True)
    return card("Model A mean field (eq. 2)", rows, fig)


def ring_trajectory_html(tr: Any) -> str:
    """A mean-field trajectory of Model B (eq. 5): the growth of <|zeta|>(t)."""
    ring = tr.ring
    z = tr.zeta_abs_mean
    rows = [("N, tau, kappa", f"{ring.N}, {num(ring.tau)}, {num(ring.kappa)}"),
            ("rho", num(tr.rho)), ("seed", _seed(None)), ("method", tr.method),
            ("t", f"{num(tr.t[0])} to {num(tr.t[-1])}"),
            ("<|zeta|> start, end", f"{num(z[0])}, {num(z[-1])}")]
    positive = bool(np.all(z > 0))
    fig = plot([(tr.t, z, "<|zeta|>")], xlabel="t", ylabel="<|zeta|>", logy=positive)
    return card("Model B mean field (eq. 5)", rows, fig)


def ensemble_html(ens: Any) -> str:
    """A batch of stochastic runs: provenance, the final numbers and x(t) or <|zeta|>(t)."""
    d = ens.data
    a = d.attrs
    rows: list[tuple[str, Any]] = [("model", a.get("model", "?")),
                                   ("engine", a.get("engine", "?")), ("seed", a.get("seed")),
                                   ("replicates", d.sizes.get("replicate", 1))]
    rows.append(("parameters", ", ".join(f"{k} = {num(v) if isinstance(v, float) else v}"
                                         for k, v in _params(a).items()
                                         if v is not None and k != "replicates")))
    fig = ""
    for key, label in (("x", "x"), ("zeta_abs_mean", "<|zeta|>")):
        if key in d and "t" in d[key].dims:
            y = d[key]
            mean = y.mean("replicate") if "replicate" in y.dims else y
            n = d.sizes.get("replicate", 1)
            sem = (y.std("replicate", ddof=1) / math.sqrt(n)) if n > 1 else None
            rows.append((f"{label} at t = {num(d['t'].values[-1])}",
                         pm(float(mean[-1]), None if sem is None else float(sem[-1]))))
            band = None if sem is None else (d["t"].values, mean - sem, mean + sem)
            fig = plot([(d["t"].values, mean.values, label)], xlabel="t", ylabel=label,
                       band=band)
            break
    rows.append(("schelling", a.get("schelling_version", "?")))
    return card(type(ens).__name__, rows, fig)


def unjamming_html(res: Any) -> str:
    """An unjamming study: P_unjam, the median time and the survival curve S(t)."""
    s = res.summary()
    p, med = res.p_unjam, res.median_time
    rows = [("K, T, N", f"{s['K']}, {s['T']}, {s['N']}"), ("rho", num(s["rho"])),
            ("t_max", num(s["t_max"])), ("seed", s["seed"]), ("replicates", s["replicates"]),
            ("unjammed / absorbed / censored",
             f"{s['unjammed']} / {s['absorbed']} / {s['censored']}"),
            (f"P_unjam ({num(s['confidence'], 2)} CI)",
             f"{num(p.value)} [{num(p.lo)}, {num(p.hi)}]"),
            ("median unjamming time", f"{num(med.value)} [{num(med.lo)}, {num(med.hi)}]")]
    sc = res.survival  # drawn on to the end of observation (a step curve holds its value)
    t, S, lo, hi = (np.append(v, v[-1]) for v in (sc.t, sc.S, sc.lo, sc.hi))
    t[-1] = max(sc.t_end, sc.t[-1])
    fig = plot([(t, S, "S(t)")], xlabel="t", ylabel="S(t) (still jammed)", band=(t, lo, hi),
               step=True, ylim=(0, 1.05))
    return card("Unjamming of finite cities (Model A)", rows, fig)


def jamming_point_html(jp: Any) -> str:
    """A mean-field jamming point rho_c(K, T) with its bracket."""
    rows = [("K, T", f"{jp.K}, {jp.T}"), ("seed", _seed(None))]
    if jp.has_transition:
        rows += [("rho_c", pm(jp.rho_c, jp.uncertainty, 6)),
                 ("bracket", f"[{num(jp.bracket[0], 6)}, {num(jp.bracket[1], 6)}]"),
                 ("eigenvalue estimate", num(jp.eigenvalue_estimate, 6))]
    else:
        rows.append(("rho_c", "none: no transition"))
    rows += [("method", jp.method), ("strategy", jp.strategy), ("integrations", jp.integrations)]
    if jp.note:
        rows.append(("note", jp.note))
    return card("Jamming point of the mean field", rows)


def lattice_jamming_point_html(jp: Any) -> str:
    """A lattice jamming point: the logistic fit to frozen/unfrozen runs."""
    rows = [("rho_c", pm(jp.rho_c, jp.rho_c_err)), ("width w", num(jp.width)),
            ("crossing of 1/2 (check)", num(jp.rho_c_interp)), ("runs", jp.n_runs),
            ("undecided", jp.undecided),
            ("seed", getattr(jp, "seed", "that of the runs it was fitted to"))]
    return card("Jamming point of the lattice (logistic fit)", rows)


def city_fate_html(fate: Any) -> str:
    """One city of an unjamming study."""
    rows = [("replicate", fate.replicate), ("seed", "that of its study (replicate above)"),
            ("status", fate.status), ("rho (effective)", num(fate.rho_effective)),
            ("unjamming time", num(fate.unjamming_time)), ("absorbed", fate.absorbed),
            ("x start, end", f"{num(fate.x0)}, {num(fate.x_end)}"), ("moves", fate.moves),
            ("t_end", num(fate.t_end))]
    return card("A city's fate", rows)


def report_html(report: Any) -> str:
    """The paper's numbers beside ours: the counts, the rows, the figures' seeds."""
    rows = [(r.figure, r.quantity, r.paper, r.ours, r.verdict) for r in report.rows]
    seeds = {name: _seed(info.get("seed")) for name, info in report.figures.items()
             if info.get("computed")}
    extra = (f'<p style="margin: 4px 0">{esc(report.counts())}</p>'
             + grid(("Fig.", "Quantity", "Paper", "Ours", "Verdict"), rows, limit=40))
    return card("Rogers & McKane (2012), reproduced",
                [("created", report.created), ("seed", ", ".join(
                    f"{k}: {v}" for k, v in seeds.items()) or "\u2013")], extra=extra)


def reproduction_html(rep: Any) -> str:
    rows = [("written to", rep.out), ("figures", ", ".join(f"{f.name} ({f.status})"
                                                         for f in rep.figures)),
            ("seconds", num(rep.seconds, 3))]
    return card("Reproduction", rows) + report_html(rep.report)


def collection_html(col: Any) -> str:
    """A sweep's table: its size, seed, where it was written, and its first rows."""
    prov = col.provenance or {}
    rows = [("rows", len(col.table)), ("done / failed / total",
                                       f"{col.done} / {col.failed} / {col.total}"),
            ("seed", _seed(prov.get("sweep_seed"))), ("table", col.table_path),
            ("dataset", dict(col.dataset.sizes))]
    t = col.table
    cells = [[num(v) if isinstance(v, float) else v for v in r] for r in t.itertuples(False)]
    return card("Sweep", rows, extra=grid([str(c) for c in t.columns], cells))


def sweep_status_html(st: Any) -> str:
    rows = [("directory", st.directory), ("kind", st.kind), ("seed", _seed(st.seed)),
            ("done / failed / left / total", f"{st.done} / {st.failed} / {st.left} / {st.total}"),
            ("backend", st.backend or "\u2013"), ("elapsed (s)", num(st.elapsed, 3))]
    extra = grid(("task", "error"), [(f.task_id, f.error) for f in st.failures], limit=5) \
        if st.failures else ""
    return card("Sweep status", rows, extra=extra)
