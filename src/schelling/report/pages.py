"""The report's numbers on the pages (README, conventions), made from the shipped full run.

``docs/data/report.json`` is the ``report.json`` that ``schelling reproduce`` (full settings,
seed 1) writes; the documentation build regenerates the pages' report tables and sentences from
it (docs/_ext/generated.py), so no page types a number of the report by hand.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

#: The shipped full run's report, under the repository's root.
REPORT = Path("docs") / "data" / "report.json"


def load(root: str | Path = ".") -> dict[str, Any]:
    """The shipped report (``report.json`` of a full ``schelling reproduce``)."""
    return json.loads((Path(root) / REPORT).read_text(encoding="utf-8"))


def _row(data: dict[str, Any], key: str) -> dict[str, Any]:
    for row in data["rows"]:
        if row["key"] == key:
            return row
    raise KeyError(f"the shipped report has no row {key!r}")


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def provenance(data: dict[str, Any]) -> str:
    """Which run the numbers come from."""
    seeds = sorted({str(f.get("seed")) for f in data["figures"].values()
                    if f.get("computed") and f.get("seed") is not None})
    return (f"`schelling reproduce` with the full settings (seed {', '.join(seeds) or '1'}), "
            f"schelling {data.get('schelling_version', '?')}, {data['created'][:10]}")


def summary_table(root: str | Path = ".") -> str:
    """The report's rows: figure, quantity, the paper's number, ours, the tolerance, the
    verdict (a "no" in bold), with the run they come from."""
    data = load(root)
    lines = ["| Fig. | quantity | paper | here | tolerance | verdict |",
             "|---|---|---|---|---|---|"]
    for r in data["rows"]:
        verdict = f"**{r['verdict']}**" if r.get("agrees") is False else r["verdict"]
        lines.append("| " + " | ".join(_cell(c) for c in (
            r["figure"], r["quantity"], r["paper"], r["ours"], r["tolerance"], verdict)) + " |")
    lines += ["", f"From {provenance(data)}: {data['agreed']} rows agree with the paper, "
              f"{data['disagreed']} differ; {data['consistent']} checks of our own numbers are "
              f"consistent, {data['inconsistent']} inconsistent."]
    return "\n".join(lines) + "\n"


def fig3_exponent(root: str | Path = ".") -> str:
    """The relaxation time's exponent as the report gives it (the local slopes with the
    leading correction to scaling; a straight line through all points is biased)."""
    data = load(root)
    r = _row(data, "R_exponent")
    return (f"The report's Fig. 3 row ({provenance(data)}): {r['ours']}; verdict "
            f"{r['verdict']}, tolerance {r['tolerance']}.")
