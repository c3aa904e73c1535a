"""The report rendered: its table as Markdown, as JSON (a dict) and as a self-contained HTML
page with the figures embedded."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from typing import Any

from ..errors import SchellingError
from .rows import Row, _clean, _compact


@dataclass(frozen=True)
class Report:
    """The table of the paper's numbers beside ours, and what it was computed from."""

    rows: list[Row]
    figures: dict[str, dict[str, Any]]
    created: str = field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import report_html
        return report_html(self)

    def row(self, key: str) -> Row:
        for r in self.rows:
            if r.key == key:
                return r
        raise SchellingError(f"no row {key!r} in the report; rows: "
                             f"{', '.join(r.key for r in self.rows)}")

    def _count(self, check: bool, agrees: bool) -> int:
        return sum(1 for r in self.rows if r.check == check and r.agrees is agrees)

    @property
    def agreed(self) -> int:
        """Rows that agree with the paper."""
        return self._count(False, True)

    @property
    def disagreed(self) -> int:
        """Rows that differ from the paper."""
        return self._count(False, False)

    @property
    def consistent(self) -> int:
        return self._count(True, True)

    @property
    def inconsistent(self) -> int:
        return self._count(True, False)

    @property
    def not_compared(self) -> int:
        return sum(1 for r in self.rows if r.agrees is None)

    def counts(self) -> str:
        return (f"{self.agreed} rows agree with the paper, {self.disagreed} differ; "
                f"{self.consistent} checks of our own numbers are consistent, "
                f"{self.inconsistent} inconsistent; {self.not_compared} not compared.")

    def to_dict(self) -> dict[str, Any]:
        from .. import __version__

        return {"created": self.created, "schelling_version": __version__,
                "figures": self.figures,
                "agreed": self.agreed, "disagreed": self.disagreed,
                "consistent": self.consistent, "inconsistent": self.inconsistent,
                "not_compared": self.not_compared,
                "rows": [_clean(asdict(r) | {"verdict": r.verdict}) for r in self.rows]}

    def _title(self) -> tuple[str, str]:
        from .. import __version__

        return ("Rogers & McKane (2012), reproduced",
                "Jamming and pattern formation in models of segregation, Phys. Rev. E 85, "
                f"041136. Computed by schelling {__version__} on {self.created}.")

    COLUMNS = ("Fig.", "Quantity", "Paper", "Ours", "Tolerance", "Verdict", "Note")

    def _cells(self, r: Row) -> list[str]:
        return [r.figure, r.quantity, r.paper, r.ours, r.tolerance, r.verdict, r.note]

    def to_markdown(self) -> str:
        title, subtitle = self._title()
        lines = [f"# {title}", "", f"*{subtitle}*", "",
                 "| " + " | ".join(self.COLUMNS) + " |",
                 "|" + "---|" * len(self.COLUMNS)]
        for r in self.rows:
            cells = self._cells(r)
            if r.agrees is False:
                cells[5] = f"**{cells[5]}**"
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines += ["", self.counts(), "", "## Figures", ""]
        for name, info in self.figures.items():
            if not info.get("computed", False):
                lines.append(f"- **{name}**: not computed.")
                continue
            seed = "none (deterministic)" if info["seed"] is None else info["seed"]
            lines.append(f"- **{name}** (`{name}.png`, `{name}.pdf`, data `{name}.nc`): "
                         f"{info['caption']}. Preset `{info['preset']}`, seed {seed}; "
                         f"settings: {_compact(json.loads(info['parameters']))}.")
        return "\n".join(lines) + "\n"

    def to_html(self, images: Mapping[str, bytes] | None = None) -> str:
        """The report as one self-contained HTML page; ``images`` maps a figure's name to its
        PNG bytes, embedded as base64 (no external file is referenced)."""
        title, subtitle = self._title()
        esc = html.escape
        head = "".join(f"<th>{esc(c)}</th>" for c in self.COLUMNS)
        body = []
        for r in self.rows:
            css = {True: "ok", False: "bad", None: "none"}[r.agrees]
            cells = "".join(f"<td>{esc(c)}</td>" for c in self._cells(r))
            body.append(f'<tr class="{css}">{cells}</tr>')
        figures = []
        for name, info in self.figures.items():
            if not info.get("computed", False):
                figures.append(f"<li><b>{esc(name)}</b>: not computed.</li>")
                continue
            png = (images or {}).get(name)
            img = (f'<img alt="{esc(name)}" src="data:image/png;base64,'
                   f'{base64.b64encode(png).decode("ascii")}">' if png else "")
            seed = "none (deterministic)" if info["seed"] is None else info["seed"]
            figures.append(
                f'<figure id="{esc(name)}">{img}<figcaption><b>{esc(name)}</b>: '
                f"{esc(info['caption'])}. Preset <code>{esc(str(info['preset']))}</code>, "
                f"seed {esc(str(seed))}; settings: "
                f"{esc(_compact(json.loads(info['parameters'])))}.</figcaption></figure>")
        return _HTML.format(title=esc(title), subtitle=esc(subtitle), head=head,
                            body="\n".join(body), counts=esc(self.counts()),
                            figures="\n".join(figures))


_HTML = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 75em; margin: 2em auto; padding: 0 1em;
       color: #222; }}
table {{ border-collapse: collapse; font-size: 0.9em; }}
th, td {{ border: 1px solid #ccc; padding: 0.3em 0.5em; vertical-align: top; text-align: left; }}
th {{ background: #f2f2f2; }}
tr.bad td:nth-child(6) {{ color: #b2182b; font-weight: bold; }}
tr.ok td:nth-child(6) {{ color: #1a7a1a; }}
tr.none td:nth-child(6) {{ color: #777; }}
figure {{ display: inline-block; max-width: 36em; margin: 1em 1em 1em 0; vertical-align: top; }}
figure img {{ max-width: 100%; }}
figcaption {{ font-size: 0.85em; }}
</style></head>
<body>
<h1>{title}</h1>
<p><i>{subtitle}</i></p>
<table><thead><tr>{head}</tr></thead><tbody>
{body}
</tbody></table>
<p>{counts}</p>
<h2>Figures</h2>
{figures}
</body></html>
"""


