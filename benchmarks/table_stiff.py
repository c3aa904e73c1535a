"""The tables of docs/performance.md, "Stiff integrators", from the committed JSON.

    python benchmarks/table_stiff.py

Reads benchmarks/results/rho_c.json (bench_rho_c.py) and stiff_candidates.json
(bench_stiff_candidates.py) and prints Markdown.
"""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def _mega(x: float) -> str:
    return f"{x / 1e6:.3f} M" if x >= 1e5 else f"{x / 1e3:.1f} k"


def rho_c_table() -> str:
    data = json.loads((RESULTS / "rho_c.json").read_text())
    out = ["| ρ_c to a bracket of | adaptive (DP5) | stiff (CVODE) | rodas4 | "
           "f-evals, adaptive → stiff | brackets overlap |", "|---|---|---|---|---|---|"]
    for row in data["rows"]:
        b, a = row["before"], row["after"]
        r = row.get("rodas4")
        rodas = f"{r['wall_s']:.1f} s" if r else "–"
        out.append(f"| {row['case']} | {b['wall_s']:.1f} s | {a['wall_s']:.1f} s | "
                   f"{rodas} | {_mega(b['nfev'])} → "
                   f"{_mega(a['nfev'])} | {'yes' if row['brackets_overlap'] else 'NO'} |")
    load = data["load_average"]
    out.append("")
    out.append(f"(load average {load[0]:.1f} at the end of the run, {data['cores']} cores)")
    for f in data.get("fresh_process") or []:
        out.append(f"- fresh process, K = 9, T = 3 to 10⁻⁹ with the eigenvalue estimate, "
                   f"{f['method']}: first call {f['first_call_s']:.2f} s, second "
                   f"{f['second_call_s']:.2f} s")
    return "\n".join(out)


def candidates_table() -> str:
    data = json.loads((RESULTS / "stiff_candidates.json").read_text())
    out = ["| case, rtol | candidate | wall | f-evals | LU or Jacobians | max rel. error "
           "(W) |", "|---|---|---|---|---|---|"]
    for r in data["rows"]:
        lu = r["nlu"] if r["nlu"] is not None else "–"
        out.append(f"| {r['case']}, {r['rtol']:.0e} | {r['candidate']} | {r['wall_s']:.3f} s "
                   f"| {r['nfev']} | {lu} | {r['max_rel_error']:.1e} "
                   f"({r['W_rel_error']:.1e}) |")
    out.append("")
    out.append(f"(load average {data['load_average'][0]:.1f}, {data['cores']} cores)")
    return "\n".join(out)


if __name__ == "__main__":
    print(candidates_table())
    print()
    print(rho_c_table())
