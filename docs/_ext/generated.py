"""Numbers on the pages come from data in the repository, never typed by hand.

A page marks each generated part (a table, a list, a sentence) as a region::

    <!-- generated: NAME -->
    ...the text, as generated...
    <!-- end generated -->

``NAME`` is a key of :data:`SOURCES`: a function that reads the repository's shipped data or
benchmark results and returns the region's Markdown. When the documentation builds, every
region is regenerated from its source (Sphinx's ``source-read`` event), so the built site shows
what the data say; the copy in the file keeps the page readable where it is not built, and
``tests/test_docs_numbers.py`` fails when the two differ, or when a page quotes a run time or a
speed outside a region.

Each source is ``"module:function"`` (a module of the package) or ``"path/file.py:function"``
(a script of the repository, such as ``benchmarks/tables.py``); the function takes the
repository's root folder.
"""

from __future__ import annotations

import importlib
import importlib.util
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]

REGION = re.compile(r"(?P<open><!-- generated: (?P<name>[\w.:/-]+) -->\n)(?P<body>.*?)"
                    r"(?P<close><!-- end generated -->)", re.S)

#: Region name -> where its text is made.
SOURCES: dict[str, str] = {
    "performance.rho-c": "benchmarks/tables.py:rho_c_table",
    "performance.stiff-candidates": "benchmarks/tables.py:stiff_candidates_table",
    "performance.meanfield": "benchmarks/tables.py:meanfield_table",
    "performance.rules": "benchmarks/tables.py:rules_table",
    "performance.engines": "benchmarks/tables.py:engines_table",
    "performance.lattice-command": "benchmarks/tables.py:lattice_command_table",
    "performance.lattice-kernel": "benchmarks/tables.py:lattice_kernel_table",
    "performance.lattice-phases": "benchmarks/tables.py:lattice_phases_table",
    "performance.mesa": "benchmarks/tables.py:mesa_table",
    "performance.explore": "benchmarks/tables.py:explore_table",
    "explore.room": "benchmarks/tables.py:explore_room_table",
    "explore.limits": "benchmarks/tables.py:explore_limits_text",
    "performance.ring": "benchmarks/tables.py:ring_text",
    "performance.sweep": "benchmarks/tables.py:sweep_text",
    "performance.startup": "benchmarks/tables.py:startup_table",
    "performance.jamming-commands": "benchmarks/tables.py:jamming_commands_table",
    "performance.phase-diagram-command": "benchmarks/tables.py:phase_diagram_command_table",
    "finite-cities.speed": "benchmarks/tables.py:unjamming_text",
    "reproduce.run-time": "benchmarks/tables.py:reproduce_text",
    "finite-cities.activation": "schelling.studies.activation:page_table",
    "finite-cities.in-short": "schelling.studies.finite_cities_tables:in_short_text",
    "finite-cities.criterion": "schelling.studies.finite_cities_tables:criterion_region",
    "finite-cities.agreement": "schelling.studies.finite_cities_tables:agreement_region",
    "finite-cities.transition": "schelling.studies.finite_cities_tables:transition_region",
    "finite-cities.collapse": "schelling.studies.finite_cities_tables:collapse_region",
    "finite-cities.below": "schelling.studies.finite_cities_tables:below_region",
    "finite-cities.at-rho-c": "schelling.studies.finite_cities_tables:at_rho_c_region",
    "going-further.finite-size": "schelling.studies.finite_size:page_table",
    "conventions.converged": "schelling.studies.euler_step:converged_text",
    "conventions.euler": "schelling.studies.euler_step:page_table",
    "lattice.jamming-setups": "schelling.studies.lattice_jamming:setups_table",
    "report.summary": "schelling.report.pages:summary_table",
    "sweep.kinds": "schelling.studies.kinds:page_table",
    "report.fig3-exponent": "schelling.report.pages:fig3_exponent",
    "lattice-phases.gauvin-destination": "schelling.studies.gauvin_destination:page_tables",
    "lattice-phases.t-s": "schelling.studies.gauvin_destination:t_s_table",
    "lattice-phases.t-f": "schelling.studies.lattice_phases_tables:t_f_region",
    "lattice-phases.rho-f": "schelling.studies.lattice_phases_tables:rho_f_region",
    "lattice-phases.s-long": "schelling.studies.lattice_phases_tables:s_long_region",
    "lattice-phases.twin": "schelling.studies.lattice_phases_tables:twin_region",
    "lattice-phases.twin-fit": "schelling.studies.lattice_phases_tables:twin_fit_region",
    "lattice-phases.geometry": "schelling.studies.lattice_phases_tables:geometry_region",
    "lattice-phases.t-s-line": "schelling.studies.lattice_phases_tables:t_s_line_region",
    "lattice-phases.t-f-nature": "schelling.studies.lattice_phases_tables:t_f_nature_region",
    "lattice-phases.t-s-nature": "schelling.studies.lattice_phases_tables:t_s_nature_region",
    "rules.asymmetric": "schelling.studies.rule_variants_tables:asymmetric_region",
    "rules.phi": "schelling.studies.rule_variants_tables:phi_region",
    "rules.thaw": "schelling.studies.rule_variants_tables:thaw_region",
    "rules.push": "schelling.studies.rule_variants_tables:push_region",
    "lattice-rules.example": "schelling.studies.lattice_rules_tables:example_region",
    "conventions.strictness": "schelling.studies.conventions_tables:strictness_region",
    "conventions.interface": "schelling.studies.conventions_tables:interface_region",
    "conventions.stability": "schelling.studies.conventions_tables:stability_region",
    "conventions.ring-boundary": "schelling.studies.conventions_tables:boundary_region",
    "conventions.ring-rates": "schelling.studies.conventions_tables:rates_region",
    "patch-patterns.rates": "schelling.studies.patch_patterns:rates_table",
    "patch-patterns.order": "schelling.studies.patch_patterns:order_table",
    "patch-patterns.chicago": "schelling.studies.patch_patterns:chicago_table",
}


def _load(spec: str) -> Callable[[Path], str]:
    where, _, name = spec.rpartition(":")
    if where.endswith(".py"):
        path = ROOT / where
        module_spec = importlib.util.spec_from_file_location(f"_generated_{path.stem}", path)
        if module_spec is None or module_spec.loader is None:
            raise ImportError(f"cannot load {where}")
        module = importlib.util.module_from_spec(module_spec)
        module_spec.loader.exec_module(module)
    else:
        module = importlib.import_module(where)
    return getattr(module, name)


def render(name: str, root: Path = ROOT) -> str:
    """The region's text, made afresh from its source (ends with a newline)."""
    if name not in SOURCES:
        raise KeyError(f"no source for the generated region {name!r}")
    text = _load(SOURCES[name])(root)
    return text.rstrip("\n") + "\n"


def regions(text: str) -> list[tuple[str, str]]:
    """(name, body) of every region of a page."""
    return [(m["name"], m["body"]) for m in REGION.finditer(text)]


def regenerate(text: str, root: Path = ROOT) -> str:
    """The page with every region's body made afresh."""
    return REGION.sub(lambda m: m["open"] + render(m["name"], root) + m["close"], text)


def _source_read(app: Any, docname: str, source: list[str]) -> None:
    if "<!-- generated:" in source[0]:
        source[0] = regenerate(source[0])


def setup(app: Any) -> dict[str, Any]:
    app.connect("source-read", _source_read)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


def pages(root: Path = ROOT) -> list[Path]:
    """README.md and every page of docs/ (not the built site)."""
    found = [root / "README.md", *sorted((root / "docs").rglob("*.md"))]
    return [p for p in found if "_build" not in p.parts and "jupyter_execute" not in p.parts]


def main() -> None:
    """Rewrite every page's regions from their sources (``python docs/_ext/generated.py``)."""
    for page in pages():
        text = page.read_text(encoding="utf-8")
        fresh = regenerate(text)
        if fresh != text:
            page.write_text(fresh, encoding="utf-8")
            print(f"regenerated {page.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
