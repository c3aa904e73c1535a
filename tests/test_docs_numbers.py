"""Every number on a page has one source.

Run times, speeds and generated tables on the pages (README.md and docs/) live in regions that
the documentation build regenerates from the repository's data and benchmark results
(docs/_ext/generated.py). These tests fail when a region's text differs from what its source
makes now, and when a page quotes a run time or a speed outside a region.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _generated():
    spec = importlib.util.spec_from_file_location("generated", ROOT / "docs/_ext/generated.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


generated = _generated()
PAGES = generated.pages(ROOT)

#: A quoted duration: "8 s", "about 7 minutes", "0.12-0.20 s", "38 min" (not "4.06 s.e.").
DURATION = re.compile(r"(?<![\w.=^/])\d+(?:\.\d+)?(?:\s?[–-]\s?\d+(?:\.\d+)?)?\s?"
                      r"(?:s|ms|µs|min|minutes?|seconds?|hours?)(?![\w.-]|\.e)")
#: A quoted speed or speed-up: "1.9e7 attempts per wall second", "2.1×", "4.3x faster" (a
#: number within a few words of "per second"; "frames per second" alone names a quantity).
SPEED = re.compile(r"\d[\d.,]*(?:e[+-]?\d+|\s?×\s?10\S*)?\s+(?:\S+\s+){0,3}?per (?:wall |CPU )?"
                   r"second|\d(?:\.\d+)?×(?!\s?\d)|\dx faster")


def prose_lines(text: str) -> list[tuple[int, str]]:
    """(number, line) of the lines outside code fences and generated regions, with inline
    code blanked (a command's `--t-max 1` is not a quoted time)."""
    skip = set()
    for m in generated.REGION.finditer(text):
        first = text.count("\n", 0, m.start())
        skip.update(range(first + 1, text.count("\n", 0, m.end()) + 2))
    out, fence = [], False
    for number, line in enumerate(text.splitlines(), start=1):
        if line.lstrip().startswith(("```", ":::")):
            fence = not fence
            continue
        if fence or number in skip:
            continue
        out.append((number, re.sub(r"`[^`]*`", "``", line)))
    return out


def stray_numbers(text: str) -> list[str]:
    return [f"{number}: {m.group(0)!r} in {line.strip()[:90]!r}"
            for number, line in prose_lines(text)
            for pattern in (DURATION, SPEED) for m in pattern.finditer(line)]


def test_the_lint_catches_quoted_times_and_speeds():
    assert stray_numbers("It takes about 8 s on one core.\n")
    assert stray_numbers("a 2.1× speed-up\n")
    assert stray_numbers("1.9e7 attempts per wall second\n")
    assert stray_numbers("2.5 × 10⁷ attempts per second\n")
    assert not stray_numbers("the frames per second the page draws\n")  # names a quantity
    assert stray_numbers("| 38 min 39 s |\n")
    assert not stray_numbers("within 4.06 s.e. of the mean, T = 3, 10⁻⁹, a 3 × 3 block\n")
    assert not stray_numbers("```\nschelling simulate --t-max 5 s\n```\n")
    assert not stray_numbers("run `schelling reproduce --t-max 1`\n")
    region = "<!-- generated: performance.ring -->\ntakes 0.7 s\n<!-- end generated -->\n"
    assert not stray_numbers(region)
    assert stray_numbers(region + "but 9 s here\n")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_page_quotes_a_time_or_a_speed_outside_a_generated_region(page):
    problems = stray_numbers(page.read_text(encoding="utf-8"))
    assert not problems, (f"{page.relative_to(ROOT)} quotes run times or speeds typed by hand "
                          "(put them in a generated region):\n" + "\n".join(problems))


def _is_script(name: str) -> bool:
    """A region made by a script of the repository (``benchmarks/tables.py``: reads JSON, fast),
    not by a module of the package (which may compute, e.g. a bootstrap)."""
    return generated.SOURCES.get(name, "").rpartition(":")[0].endswith(".py")


def _check_regions(page: Path, scripts: bool, text: str | None = None) -> int:
    """Check the regions of ``page`` (or of ``text``, said to be ``page``) made by scripts or
    by the package; return how many were checked."""
    text = page.read_text(encoding="utf-8") if text is None else text
    checked = 0
    for name, body in generated.regions(text):
        assert name in generated.SOURCES, f"{page.name}: region {name!r} has no source"
        if _is_script(name) != scripts:
            continue
        fresh = generated.render(name)
        assert body == fresh, (f"{page.relative_to(ROOT)}: the region {name!r} differs from its "
                               f"source {generated.SOURCES[name]}; regenerate it with "
                               "`python docs/_ext/generated.py`")
        checked += 1
    return checked


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_generated_regions_match_their_sources(page):
    _check_regions(page, scripts=True)


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_regions_made_by_the_package_match_their_sources(page):
    _check_regions(page, scripts=False)


def test_the_performance_page_is_generated_from_the_benchmarks():
    page = ROOT / "docs" / "performance.md"
    text = page.read_text(encoding="utf-8")
    names = [name for name, _ in generated.regions(text)]
    assert len(names) >= 10 and all(_is_script(name) for name in names)
    stale = text.replace("<!-- end generated -->", "1 s\n<!-- end generated -->", 1)
    with pytest.raises(AssertionError, match="differs from its source"):
        _check_regions(page, scripts=True, text=stale)


def test_a_stale_region_is_caught(tmp_path):
    text = "<!-- generated: x -->\nold\n<!-- end generated -->\n"
    assert generated.regions(text) == [("x", "old\n")]
    with pytest.raises(KeyError):
        generated.regenerate(text)


# ---- the jamming point of K = 9, T = 3 ------------------------------------------------------
#: A decimal with at least 7 digits after the point, as the pages write rho_c.
_RHO = re.compile(r"(?<![\d.])0\.0796\d{3,}")


def _rho_c_sources() -> list[tuple[str, float, float]]:
    """(name, value, uncertainty) of every rho_c(9, 3) the shipped full report measured."""
    import json

    report = json.loads((ROOT / "docs/data/report.json").read_text(encoding="utf-8"))
    return [(r["key"], r["ours_value"], r["ours_uncertainty"] or 0.0) for r in report["rows"]
            if r["key"] in ("rho_c", "rho_c_eigen", "rho_c_euler")]


def quoted_rho_c_mismatches(text: str, sources: list[tuple[str, float, float]]) -> list[str]:
    """Numbers within 1e-6 of the converged rho_c (a quoted rho_c of K = 9, T = 3, or its
    Euler value at dt = 0.01) that no source supports to the digits printed: |x - v| must be
    at most half a unit of the last printed digit, plus the source's uncertainty, plus 5e-9
    (the half width of a 1e-8 bracket, the loosest the pages quote)."""
    converged = next(v for k, v, _ in sources if k == "rho_c")
    bad = []
    for number, line in prose_lines(text):
        for m in _RHO.finditer(line):
            x = float(m.group(0))
            if abs(x - converged) > 1e-6:
                continue  # another K, T, rule or Euler step
            half = 0.5 * 10.0 ** -(len(m.group(0)) - 2)
            if not any(abs(x - v) <= half + u + 5e-9 for _, v, u in sources):
                bad.append(f"{number}: {m.group(0)}")
    return bad


def test_the_rho_c_check_can_fail():
    sources = [("rho_c", 0.0796144845, 5e-10), ("rho_c_euler", 0.0796152596, 5e-8)]
    assert not quoted_rho_c_mismatches("rho_c = 0.0796144847 and 0.0796153\n", sources)
    assert quoted_rho_c_mismatches("rho_c = 0.0796146000\n", sources)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_quoted_rho_c_agrees_with_the_shipped_report(page):
    bad = quoted_rho_c_mismatches(page.read_text(encoding="utf-8"), _rho_c_sources())
    assert not bad, f"{page.relative_to(ROOT)} quotes a rho_c(9, 3) the report does not: {bad}"
