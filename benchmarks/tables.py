"""The run times and speeds of the pages, made from the committed benchmark results.

Each function takes the repository's root folder and returns Markdown made from the JSON in
``root/benchmarks/results/`` (written by the ``bench_*.py`` scripts beside this file), ending
with the machine and its load average during the run. ``docs/_ext/generated.py`` maps the
pages' generated regions to these functions; ``python docs/_ext/generated.py`` rewrites the
regions, and the documentation build does the same. A missing result file gives a one-line
"not measured yet" instead of a table.

    python benchmarks/tables.py [NAME ...]     # print the tables (all, or those named)
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


class _Missing(Exception):
    pass


def _results(root: Path, name: str) -> dict[str, Any]:
    path = Path(root) / "benchmarks" / "results" / name
    if not path.is_file():
        raise _Missing(name)
    return json.loads(path.read_text(encoding="utf-8"))


def _guarded(script: str, result: str) -> Callable:
    """Turn a missing result file into a sentence saying so."""
    def wrap(fn: Callable[[Path], str]) -> Callable[[Path], str]:
        def inner(root: Path) -> str:
            try:
                return fn(root)
            except _Missing:
                return (f"Not measured yet: run `python benchmarks/{script}` (it writes "
                        f"`benchmarks/results/{result}`).\n")
        inner.__name__, inner.__doc__ = fn.__name__, fn.__doc__
        return inner
    return wrap


def sci(x: float, digits: int = 2) -> str:
    """``2.5 × 10⁷`` (``digits`` significant figures)."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    exp = math.floor(math.log10(abs(x)))
    mant = round(x / 10**exp, digits - 1)
    if abs(mant) >= 10:
        mant, exp = mant / 10, exp + 1
    if exp in (0, 1, 2):
        return f"{x:.{max(digits - 1 - exp, 0)}f}"
    return f"{mant:.{digits - 1}f} × 10{str(exp).translate(_SUPERSCRIPT)}"


def _sig(v: float) -> str:
    """About two significant figures, never in e-notation."""
    return f"{v:.0f}" if v >= 10 else f"{v:.1f}" if v >= 1 else f"{v:.2g}"


def secs(x: float) -> str:
    """A duration with about two significant figures: ``0.65 s``, ``7.9 s``, ``734 s``."""
    if x < 1e-3:
        return f"{_sig(x * 1e6)} µs"
    if x < 0.1:
        return f"{_sig(x * 1e3)} ms"
    return f"{x:.2f} s" if x < 1 else f"{_sig(x)} s"


def _span(values: list[float], fmt: Callable[[float], str]) -> str:
    lo, hi = min(values), max(values)
    a, b = fmt(lo), fmt(hi)
    return a if a == b else f"{a.split(' ')[0]}–{b}" if a.split(" ")[1:] == b.split(" ")[1:] \
        else f"{a} to {b}"


def machine_line(data: dict[str, Any]) -> str:
    """The machine and its load average (1 minute) at the start and end of the run."""
    m = data.get("machine")
    if not isinstance(m, dict):  # an older file: the machine as a string, load at top level
        m = {"platform": m, "cpus": data.get("cores"), "load_average_at_end":
             data.get("load_average")}
    start, end = m.get("load_average_at_start"), m.get("load_average_at_end")
    if start and end:
        load = "–".join(dict.fromkeys((f"{start[0]:.1f}", f"{end[0]:.1f}")))
        load += " (start–end of the run, 1 minute)"
    elif end:
        load = f"{end[0]:.1f} (at the end of the run, 1 minute)"
    else:
        load = "not recorded"
    parts = [f"{m['cpus']} CPUs" if m.get("cpus") else None,
             f"Python {m['python']}" if m.get("python") else None,
             f"numba {m['numba']}" if m.get("numba") else None,
             f"schelling {m['schelling']}" if m.get("schelling") else None,
             f"commit {m['git_commit']}" if m.get("git_commit") else None]
    nice = (f"; run under `nice -n {m['niceness']}` (its wall times count the other work's "
            "share of the cores)") if m.get("niceness") else ""
    return (f"*Machine: {', '.join(p for p in parts if p) or 'not recorded'}; load average "
            f"{load}{nice}.*")


def _table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


# --- Model A's mean field -------------------------------------------------------------------

@_guarded("bench_rho_c.py", "rho_c.json")
def rho_c_table(root: Path) -> str:
    """The jamming point: each integrator (and plain bisection) side by side, one run."""
    data = _results(root, "rho_c.json")
    cols = [("before", "guided, Dormand–Prince"), ("after", "guided, CVODE (stiff)"),
            ("rodas4", "guided, RODAS4"), ("bisection", "bisection, Dormand–Prince")]
    cols = [(k, label) for k, label in cols if any(k in r for r in data["rows"])]
    rows = []
    for r in data["rows"]:
        cells = [r["case"]] + [secs(r[k]["wall_s"]) if k in r else "–" for k, _ in cols]
        cells.append(f"{r['speedup']:.2f}×" if "speedup" in r else "–")
        cells.append(" → ".join(sci(r[k]["nfev"]) for k in ("before", "after") if k in r))
        cells.append("yes" if r.get("brackets_overlap") else "no")
        rows.append(cells)
    out = [_table(["ρ_c to a bracket of"] + [label for _, label in cols]
                  + ["CVODE against DP5", "evaluations of eq. (2), DP5 → CVODE",
                     "brackets overlap"], rows)]
    fresh = [f"{secs(f['first_call_s'])} (first call) and {secs(f['second_call_s'])} "
             f"(second) with `method=\"{f['method']}\"`" for f in data.get("fresh_process") or []]
    if fresh:
        out.append("\nIn a fresh process, ρ_c(9, 3) to 10⁻⁹ with the eigenvalue estimate takes "
                   + "; ".join(fresh) + ".")
    return "\n".join(out) + "\n\n" + machine_line(data) + "\n"


@_guarded("bench_stiff_candidates.py", "stiff_candidates.json")
def stiff_candidates_table(root: Path) -> str:
    """Each candidate integrator over one window of the bottleneck, against a reference."""
    data = _results(root, "stiff_candidates.json")
    rows = [[f"{r['case']}, {r['rtol']:.0e}", r["candidate"], secs(r["wall_s"]),
             str(r["nfev"]), "–" if r["nlu"] is None else str(r["nlu"]),
             f"{r['max_rel_error']:.1e} ({r['W_rel_error']:.1e})"] for r in data["rows"]]
    return (_table(["case, rtol", "candidate", "wall", "evaluations of eq. (2)",
                    "LU or Jacobians", "max rel. error (W)"], rows) + "\n\n"
            + machine_line(data) + "\n")


@_guarded("bench_meanfield.py", "meanfield.json")
def meanfield_table(root: Path) -> str:
    """The mean field's everyday tasks (``bench_meanfield.py``), one core."""
    data = _results(root, "meanfield.json")
    rows = [[r["case"], secs(r["wall_s"]), secs(r["cpu_s"])] for r in data["rows"]]
    return (_table(["task", "wall", "CPU"], rows) + "\n\n" + machine_line(data) + "\n")


@_guarded("bench_rules.py", "rules.json")
def rules_table(root: Path) -> str:
    """Other move rules against the paper's: CPU time and its ratio to the paper's rule."""
    data = _results(root, "rules.json")
    names = {"rhs": "one evaluation of eq. (2)", "integration": "a whole integration",
             "engine": "a stochastic run, N = 1000, ρ = 0.2"}
    rows = [[names.get(r["section"], r["section"]), r["case"]
             + (f" (t = 0–{r['t_max']:g})" if "t_max" in r else ""), secs(r["cpu_s"]),
             "" if r["ratio"] is None else f"{r['ratio']:.2f}"] for r in data["rows"]]
    return (_table(["what", "case", "CPU", "against the first of its group"], rows)
            + "\n\n" + machine_line(data) + "\n")


# --- Model A's exact engines ----------------------------------------------------------------

@_guarded("bench_engine_auto.py --quick", "bench_engine_auto.json")
def engines_table(root: Path) -> str:
    """The four exact engines side by side (CPU seconds for 8 seeds, best of several), and,
    when the run measured a baseline too, its auto beside this version's."""
    data = _results(root, "bench_engine_auto.json")
    base = data.get("baseline")
    before = base["side_by_side"] if base else [None] * len(data["side_by_side"])
    rows = []
    for r, b in zip(data["side_by_side"], before, strict=True):
        best = r.get("auto_vs_best_other", r["auto_vs_best_of_micro_rf"])
        row = [f"{r['rho']:g}, t = 0–{r['t_max']:g}", f"{r['f']:.3f}",
               *(f"{r[k + '_s']:.3f}" for k in ("micro", "pairs", "rejection-free", "auto")),
               f"{best:.2f}×"]
        if b is not None:
            jammed = (f"{b['auto_vs_rf_jammed']:.2f}× → {r['auto_vs_rf_jammed']:.2f}× "
                      f"({r['seeds_rf_throughout_jammed']})"
                      if r.get("auto_vs_rf_jammed") and b.get("auto_vs_rf_jammed") else "–")
            row += [f"{b['auto_speedup']:.2f}× → {r['auto_speedup']:.2f}×",
                    f"{b['auto_vs_best_other']:.2f}× → {best:.2f}×", jammed]
        rows.append(row)
    quick = " (`--quick`: shorter runs)" if data.get("quick") else ""
    head = ["ρ, time span", "f", "micro", "pairs", "rejection-free", "auto",
            "auto against the fastest other engine"]
    if base:
        head += [f"auto over micro, before (commit {base.get('commit') or '?'}) → now",
                 "auto against the fastest other, before → now",
                 "auto against rejection-free where it ran throughout and both stayed "
                 "jammed, before → now (seeds)"]
    out = [f"CPU seconds{quick} for {data.get('seeds', 8)} seeds, best of "
           f"{data['repeats']}, N = 1000, K = {data['K']}, T = {data['T']} (f: moves per "
           "attempted step):", "", _table(head, rows)]
    cm = data.get("cost_model")
    if cm:
        pk = cm["package"]
        out.append(f"\nMeasured costs: {cm['c_p']:.1f} ns per candidate step of `pairs`, "
                   f"{cm['c_r']:.1f} ns per move of `rejection-free` (ratio {cm['ratio']:.2f}); "
                   f"the package's `auto` uses {pk['c_p']:g} and {pk['c_r']:g} "
                   f"(ratio {pk['ratio']:.2f}).")
    try:
        micro = _results(root, "bench_wellmixed_stochastic.json")["micro_throughput"]
        rates = [r["steps_per_s"] for r in micro]
        load = _results(root, "bench_wellmixed_stochastic.json")["machine"]
        load = load.get("load_average_at_end") or [float("nan")]
        out.append(f"\n`micro` makes {sci(min(rates))} to {sci(max(rates))} attempted steps "
                   "per wall second at N = 1000 (`bench_wellmixed_stochastic.py`, load average "
                   f"{load[0]:.1f} at its end).")
    except _Missing:
        pass
    return "\n".join(out) + "\n\n" + machine_line(data) + "\n"


# --- the lattice ----------------------------------------------------------------------------

def _lattice_names(data: dict[str, Any]) -> list[str]:
    return [n for n in ("baseline", "this") if n in data.get("versions", {})]


def _baseline_label(data: dict[str, Any]) -> str:
    commit = data.get("baseline_commit")
    return f"before (commit {commit})" if commit else "before"


@_guarded("bench_lattice.py --baseline DIR/src", "bench_lattice.json")
def lattice_command_table(root: Path) -> str:
    """The whole ``schelling simulate lattice`` process, this version (and a baseline)."""
    data = _results(root, "bench_lattice.json")
    w, names = data["whole_command"], _lattice_names(data)
    head = [""] + [_baseline_label(data) if n == "baseline" else "now" for n in names]
    wall = [w[n]["best_wall"] for n in names]
    cpu = [w[n]["best_cpu"] for n in names]
    rows = [["attempts per wall second"] + [sci(x["attempts_per_wall_second"]) for x in wall],
            ["attempts per CPU second"] + [sci(x["attempts_per_cpu_second"]) for x in cpu],
            ["wall seconds"] + [f"{x['wall_seconds']:.2f}" for x in wall],
            ["CPU seconds"] + [f"{x['cpu_seconds']:.2f}" for x in cpu]]
    if len(names) == 2:
        head.append("ratio")
        for row, best, key in ((rows[0], wall, "attempts_per_wall_second"),
                               (rows[1], cpu, "attempts_per_cpu_second")):
            row.append(f"{best[1][key] / best[0][key]:.2f}×")
        rows[2].append("")
        rows[3].append("")
    runs = len(w[names[-1]]["runs"])
    all_wall = ", ".join(f"{r['wall_seconds']:.2f}" for r in w[names[-1]]["runs"])
    text = (f"`{w['command']}` ({sci(w['attempts'])} attempted moves), best of {runs} "
            f"(now, every run: {all_wall} s wall):\n\n" + _table(head, rows))
    pieces = {k: v for k, v in w.get("this_pieces", {}).items() if k != "note"}
    if pieces:
        text += ("\n\nWhere the time goes now (the command's path, piece by piece in one fresh "
                 "process):\n\n" + _table(["piece", "CPU seconds", "wall seconds"], [
                     [name, f"{p['cpu_seconds']:.3f}", f"{p['wall_seconds']:.3f}"]
                     for name, p in pieces.items()]))
    return text + "\n\n" + machine_line(data) + "\n"


@_guarded("bench_lattice.py --baseline DIR/src", "bench_lattice.json")
def lattice_kernel_table(root: Path) -> str:
    """Attempted moves per CPU second of the lattice kernel, recording only at the ends."""
    data = _results(root, "bench_lattice.json")
    names = _lattice_names(data)
    head = ["rule, L, ρ"] + [_baseline_label(data) if n == "baseline" else "now"
                             for n in names] + (["ratio"] if len(names) == 2 else [])
    rows = []
    for r in data["kernel"]:
        frozen = " (freezes)" if r[names[-1]].get("frozen") else ""
        speeds = [r[n]["attempts_per_cpu_second"] for n in names]
        rows.append([f"{r['rule']}, {r['L']}, {r['rho']:g}{frozen}"] + [sci(x) for x in speeds]
                    + ([f"{speeds[1] / speeds[0]:.2f}×"] if len(speeds) == 2 else []))
    return ("Attempted moves per CPU second:\n\n" + _table(head, rows) + "\n\n"
            + machine_line(data) + "\n")


def _versus(row: dict[str, Any], ours: str, theirs: str) -> str:
    a, ea = row[f"{ours}_mean"], row[f"{ours}_sem"]
    b, eb = row[f"{theirs}_mean"], row[f"{theirs}_sem"]
    z = (a - b) / math.hypot(ea, eb) if ea or eb else 0.0
    return f"{a:.4f} ± {ea:.4f} against {b:.4f} ± {eb:.4f} ({z:+.1f} s.e.)"


@_guarded("bench_lattice_mesa.py", "bench_lattice_mesa.json")
def mesa_table(root: Path) -> str:
    """Mesa's Schelling model against the package's classic preset, same protocol."""
    data = _results(root, "bench_lattice_mesa.json")
    rows, checks = [], []
    for r in data["rows"]:
        rows.append([r["protocol"], f"{1e3 * r['mesa_median_seconds']:.0f} ms",
                     f"{1e3 * r['schelling_median_seconds']:.2f} ms", f"{r['speedup']:.0f}×",
                     f"{1e3 * r['schelling_simulate_median_seconds']:.2f} ms",
                     f"{r['speedup_simulate']:.0f}×"])
        after_1 = _versus(r, "schelling_unhappy_after_1", "mesa_unhappy_after_1")
        after_n = _versus(r, "schelling_unhappy", "mesa_unhappy")
        checks.append(f"{r['protocol']}: {after_1} after 1 step, {after_n} after {r['steps']}")
    runs = data["rows"][0]["runs"]
    return (f"Building the model plus {data['rows'][0]['steps']} steps, median over {runs} "
            "runs, both in one benchmark run:\n\n"
            + _table(["protocol", f"Mesa {data['mesa_version']}", "schelling, `LatticeRun`",
                      "speed-up", "schelling, `Lattice.simulate`", "speed-up"], rows)
            + f"\n\nThe fraction of agents unhappy, ours against Mesa's (mean ± standard error "
            f"over the {runs} runs; their difference in standard errors), a check that both "
            "run the same rule: " + "; ".join(checks) + ".\n\n"
            + machine_line(data) + "\n")


@_guarded("bench_lattice_phases.py", "bench_lattice_phases.json")
def lattice_phases_table(root: Path) -> str:
    """The lattice phase-diagram study's costs: a run, its recording, the observables."""
    data = _results(root, "bench_lattice_phases.json")
    rows = [[str(r["L"]), f"{r['rho']:g}", secs(r["simulate_seconds_per_unit"]),
             f"+{100 * r['recording_overhead']:.0f} %", f"+{100 * r['task_overhead']:.0f} %",
             secs(r["s_kernel_seconds"]), secs(r["s_numpy_scipy_seconds"]),
             secs(r["ndimage_label_seconds"])] for r in data["rows"]]
    return ("The rule of Gauvin et al. on free edges; CPU time, medians of repeats:\n\n"
            + _table(["L", "ρ", "a run, per unit of time", "recording every 20 units",
                      "as a sweep task", "segregation coefficient s, in the kernel",
                      "s, by numpy and scipy", "cluster labels alone (scipy)"], rows)
            + "\n\n" + machine_line(data) + "\n")


# --- the explorer ---------------------------------------------------------------------------

@_guarded("bench_explore.py --quick", "bench_explore.json")
def explore_table(root: Path) -> str:
    """The explorer in a real browser, the frames of before beside those of now: frames drawn,
    attempts simulated viewed / unwatched, the browser's CPU, the load shared with."""
    data = _results(root, "bench_explore.json")
    rows = []
    for r in data["rows"]:
        paced = [(f"now, the page paced to at most {p['at_most_fps']:g} per second", p)
                 for p in r.get("paced", [])]
        for name, p in [*r["paths"].items(), *paced]:
            lo, hi = min(p["ratios"]), max(p["ratios"])
            spread = "" if len(p["ratios"]) < 2 else f" ({lo:.2f}–{hi:.2f})"
            cores = "" if p.get("browser_cores") is None else f"{p['browser_cores']:.2f}"
            rows.append([str(r["L"]), name, f"{p['fps']:.1f}", sci(p["viewed_attempts_per_s"]),
                         f"{p['viewed_over_unwatched']:.2f}{spread}",
                         f"{p['ratio_client_wall']:.2f}", cores,
                         f"{100 * p['viewed_compute_share']:.0f} % / "
                         f"{100 * p['unwatched_compute_share']:.0f} %",
                         sci(r["bare_attempts_per_s"])])
    n = len(data["rows"][0]["paths"]["now"]["ratios"])
    other = data.get("other_cores")
    note = data.get("load_note") or ""
    load = ("" if other is None else f" The machine's other processes used {other:.2f} of its "
            f"{data['machine'].get('cpus')} cores meanwhile.") \
        + (f" {note[0].upper()}{note[1:].rstrip('.')}." if note else "")
    return (f"The twin lattice at ρ = {data['rho']:g}, {data['seconds']:g} s per measurement, "
            + ("one viewed / unwatched pair" if n == 1 else f"median of {n} viewed / "
               "unwatched pairs") + " for each frame path, the two paths in alternation." + load
            + "\n\n"
            + _table(["L", "frames", "frames per second", "attempts per second, viewed",
                      "viewed / unwatched", "the same on the client's clock",
                      "browser CPU, cores", "server time in the engine, viewed / unwatched",
                      "the engine alone (no server), attempts per second"],
                     rows) + "\n\n" + machine_line(data) + "\n")


# --- Model B, sweeps, start-up --------------------------------------------------------------

@_guarded("bench_ring.py --quick", "ring.json")
def ring_text(root: Path) -> str:
    """One replicate of the paper's Fig. 4 (Model B), and the cost per accepted hop."""
    data = _results(root, "ring.json")
    fig4 = data["fig4"]
    cpu = [r["cpu_seconds"] for r in fig4]
    ns = [r["ns_per_hop"] for r in data["by_K"] + data["by_N"] + fig4]
    return (f"One replicate of the paper's Fig. 4 (N = 10, K = 10⁶, ρ = 0.1, κ = 0.1, "
            f"τ = 0.45, to t = 16) takes {_span(cpu, secs)} of CPU ({len(fig4)} seeds); over "
            f"K = 10³–10⁶ and N = 10–{max(r['N'] for r in data['by_N'])} an accepted hop "
            f"costs {min(ns):.0f}–{max(ns):.0f} ns.\n\n" + machine_line(data) + "\n")


@_guarded("bench_sweep.py", "bench_sweep.json")
def sweep_text(root: Path) -> str:
    """What the sweep machinery costs per task, and the speed-up of two workers."""
    data = _results(root, "bench_sweep.json")
    over = data["overhead"]
    rows = [[r["backend"], f"{r['overhead_per_task_without_startup_ms']:.2f} ms",
             secs(r['startup_seconds'])] for r in over]
    speed = [[r["backend"], f"{r['seconds']:.1f} s", f"{r['speedup']:.2f}×",
              f"{r['speedup_without_startup']:.2f}×"] for r in data["speedup"]]
    return (f"The machinery's cost per task ({over[0]['tasks']} tiny tasks), beyond the task "
            "itself, and the start-up and shut-down of the backend:\n\n"
            + _table(["backend", "cost per task", "start-up and shut-down"], rows)
            + f"\n\n{data['speedup'][0]['tasks']} CPU-bound tasks of "
            f"{secs(data['heavy_task_seconds'])} each (called directly):\n\n"
            + _table(["backend", "wall", "speed-up", "speed-up without start-up"], speed)
            + "\n\n" + machine_line(data) + "\n")


@_guarded("bench_startup.py", "startup.json")
def startup_table(root: Path) -> str:
    """Start-up of the command line: median wall and CPU time of a fresh process."""
    return _commands_table(root, "startup.json")


def _commands_table(root: Path, name: str) -> str:
    data = _results(root, name)
    base = data.get("baseline")
    head = ["command", "wall", "CPU"] + ([f"wall at {base}", f"CPU at {base}",
                                          "ratio (wall)"] if base else [])
    rows = []
    for r in data["rows"]:
        cells = [f"`{r['command']}`", secs(r["current_wall_median_s"]),
                 secs(r["current_cpu_median_s"])]
        if base:
            cells += [secs(r["baseline_wall_median_s"]), secs(r["baseline_cpu_median_s"]),
                      f"{r['speedup_wall']:.2f}×"]
        rows.append(cells)
    runs = "One fresh process" if data["repeats"] == 1 else \
        f"Median of {data['repeats']} fresh processes"
    return (f"{runs}:\n\n" + _table(head, rows) + "\n\n"
            + machine_line(data) + "\n")


@_guarded("bench_startup.py --set jamming", "jamming_commands.json")
def jamming_commands_table(root: Path) -> str:
    """The jamming point's commands, whole, from the shell prompt (fresh processes)."""
    return _commands_table(root, "jamming_commands.json")


@_guarded("bench_startup.py --set diagram", "phase_diagram_command.json")
def phase_diagram_command_table(root: Path) -> str:
    """The (K, T) phase diagram to 1e-9, the whole command on two worker processes."""
    return _commands_table(root, "phase_diagram_command.json")


@_guarded("bench_reproduce.py", "reproduce.json")
def reproduce_text(root: Path) -> str:
    """How long ``schelling reproduce`` takes (``--quick``, and the full settings if timed)."""
    data = _results(root, "reproduce.json")
    by = {r["settings"]: r for r in data["rows"]}
    cpus = (data.get("machine") or {}).get("cpus", "?")
    parts = []
    if "full" in by:
        parts.append(f"`schelling reproduce` took {by['full']['wall_seconds'] / 60:.0f} min "
                     "(the full settings)")
    else:
        parts.append("`schelling reproduce` takes several minutes (the full settings)")
    if "quick" in by:
        parts.append(f"`--quick` {by['quick']['wall_seconds']:.0f} s")
    return (f"{'; '.join(parts)} (wall clock, on {cpus} CPUs shared with other work, "
            f"measured by `benchmarks/bench_reproduce.py`).\n\n" + machine_line(data) + "\n")


@_guarded("bench_unjamming.py", "bench_unjamming.json")
def unjamming_text(root: Path) -> str:
    """Following finite cities: cost per city, the early stop, the full study's estimate."""
    data = _results(root, "bench_unjamming.json")
    by_N: dict[int, list[dict]] = {}
    for r in data["cities"]:
        by_N.setdefault(r["N"], []).append(r)
    rows = [[f"10{str(round(math.log10(N))).translate(_SUPERSCRIPT)}"
             if math.log10(N).is_integer() else str(N),
             _span([r["simulate_s"] for r in rs], secs), _span([r["predict_s"] for r in rs],
                                                               secs),
             str(sum(r["cities"] for r in rs))] for N, rs in sorted(by_N.items())]
    early = [f"{r['speedup']:.1f}× at N = {r['N']}" for r in data["early_stop"]]
    est = data["full_estimate"]
    return (f"Mean CPU time of one city at ρ_c and at ρ_c + 0.6/√N, t_max = {data['t_max']:g}"
            ":\n\n"
            + _table(["N", "to follow it", "eq. (2) from its start", "cities timed"], rows)
            + "\n\nFollowing a city only until it is absorbed, or until x < 0.10, is faster "
            "than simulating the same city to t_max: " + (", ".join(early) or "not measured")
            + ". The full settings of the "
            f"study ({est['cities']} cities) would take about {est['cpu_s'] / 60:.0f} CPU "
            "minutes (the cost per city interpolated in log N from the table).\n\n"
            + machine_line(data) + "\n")


TABLES = {name: fn for name, fn in list(globals().items())
          if callable(fn) and name.endswith(("_table", "_text")) and not name.startswith("_")}


def main(argv: list[str]) -> None:
    root = Path(__file__).resolve().parent.parent
    for name in argv or TABLES:
        print(f"## {name}\n\n{TABLES[name](root)}")


if __name__ == "__main__":
    main(sys.argv[1:])


# --- the explorer for a room ----------------------------------------------------------------

@_guarded("bench_explore_room.py", "explore_room.json")
def explore_room_table(root: Path) -> str:
    """Many websocket clients playing at once: the server before its limits against now."""
    data = _results(root, "explore_room.json")
    args = data["args"]
    rows = [[str(r["L"]), r["variant"], f"{r['fps_min']:.1f} / {r['fps_median']:.1f}",
             secs(r["longest_gap_s"]),
             f"{secs(r['newcomer_median_s'])} / {secs(r['newcomer_worst_s'])}",
             f"{r['idle_rss_mb']:.0f} → {r['peak_rss_mb']:.0f} MB"] for r in data["rows"]]
    text = (f"{args['clients']} websocket clients on the same cores, the lattice at ρ = "
            f"{data['rho']:g}, every client playing flat out and acknowledging every frame for "
            f"{args['seconds']:g} s; the server of commit {data['baseline']} against now, one "
            "after the other:\n\n"
            + _table(["L", "server", "frames per tab per second (slowest / median)",
                      "longest wait for a frame",
                      f"a newcomer's first frame (median / worst of {args['newcomers']})",
                      "server memory (RSS, idle → peak)"], rows))
    now = [r for r in data["rows"] if r["variant"] == "now"]
    held = [f"{r['films_bytes'] / 2**20:.0f} MB at L = {r['L']}" for r in now
            if r.get("films_bytes") is not None]
    if held:
        text += (f"\n\nWith `--memory {args['memory']}` the films of all tabs held "
                 f"{' and '.join(held)} at the end.")
    stops = [f"{secs(r['sigterm_exit_s'])} ({r['variant']}, exit status {r['exit_code']})"
             for r in data["rows"] if r.get("sigterm_exit_s") is not None and r["L"] == 200]
    if stops:
        text += f" SIGTERM ended the server in {' and '.join(stops)}."
    b = {r["variant"]: r for r in data.get("model_b_setup", [])}
    if "before" in b and "now" in b:
        text += (f" While a tab set Model B up beside {b['now']['clients']} tabs playing at "
                 f"L = {b['now']['L']}, the players' longest wait for a frame was "
                 f"{secs(b['before']['players_longest_gap_s'])} before and "
                 f"{secs(b['now']['players_longest_gap_s'])} now.")
    return text + "\n\n" + machine_line(data) + "\n"


def explore_limits_text(root: Path) -> str:
    """The explorer's limits and fair shares, as the code sets them (not measured)."""
    sys.path.insert(0, str(Path(root) / "src"))
    from schelling.explore import fair, limits

    return (f"Defaults: at most {limits.MAX_SESSIONS} open tabs (`--max-sessions`); "
            f"{limits.MEMORY / 2**30:g} GB for the films of all tabs together (`--memory`); a "
            f"tab that sends nothing for {limits.IDLE_SECONDS / 60:g} minutes is closed. A tab "
            f"playing alone runs in slices of {fair.TICK:g} s of the clock; when n tabs play, "
            f"each slice is cut to {fair.ROUND:g}/n s (never below {fair.MIN_SLICE * 1e3:g} "
            "ms), so a round of every tab stays near one slice and each tab keeps getting "
            "frames.\n")
