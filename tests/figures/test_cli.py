from __future__ import annotations

import json

import pytest

from schelling.cli import main
from schelling.figures import ALL_FIGURES, fig3, get
from schelling.results import load


@pytest.fixture
def tiny_quick(monkeypatch, tiny):
    """Make --quick mean the tiny test settings."""
    for name in ALL_FIGURES:
        monkeypatch.setattr(get(name), "QUICK", tiny[name])


def _run(capsys, *args):
    code = main(["reproduce", *args])
    captured = capsys.readouterr()
    return code, captured


def test_json_and_resume(tmp_path, capsys, tiny_quick):
    out = tmp_path / "figs"
    code, cap = _run(capsys, "--out", str(out), "--quick", "--json", "--seed", "2",
                     "--workers", "1")
    assert code == 0
    payload = json.loads(cap.out)
    assert set(payload["figures"]) == set(ALL_FIGURES)
    assert all(f["status"] == "computed" for f in payload["figures"].values())
    for name in ALL_FIGURES:
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert (out / f"{name}.pdf").read_bytes()[:5] == b"%PDF-"
        assert load(out / f"{name}.nc").attrs["figure"] == name
    assert (out / "report.md").read_text().count("0.079615") >= 1
    page = (out / "report.html").read_text()
    # self-contained: every figure embedded, nothing fetched from elsewhere
    assert page.count('src="data:image/png;base64,') == len(ALL_FIGURES)
    assert "http" not in page.replace("<!DOCTYPE html>", "") and "href=" not in page
    assert "Tolerance" in page and "phase" in page
    rows = {r["key"]: r for r in json.loads((out / "report.json").read_text())["rows"]}
    assert rows["R_exponent"]["paper"] == "-1/2"
    assert rows["growth_rate_linear"]["ours_value"] == pytest.approx(0.8, abs=1e-12)
    assert rows["growth_rate_linear"]["verdict"] == "yes"
    assert payload["report"]["rows"] == json.loads((out / "report.json").read_text())["rows"]

    # same settings and seed: reused; another seed: the stochastic figures are recomputed
    code, cap = _run(capsys, "--out", str(out), "--quick", "--json", "--seed", "2",
                     "--only", "fig2,fig3")
    payload = json.loads(cap.out)
    assert {k: v["status"] for k, v in payload["figures"].items()} == {
        "fig2": "reused", "fig3": "reused"}
    assert payload["report"]["figures"]["phase"]["computed"]
    # the report still covers the figures not selected, from their saved data
    assert payload["report"]["figures"]["fig1"]["computed"]
    code, cap = _run(capsys, "--out", str(out), "--quick", "--json", "--seed", "5",
                     "--only", "2,3")
    payload = json.loads(cap.out)
    assert payload["figures"]["fig2"]["status"] == "computed"
    assert payload["figures"]["fig3"]["status"] == "reused"  # deterministic: no seed
    assert not payload["report"]["figures"]["fig1"]["computed"]  # seed 2 != 5
    code, cap = _run(capsys, "--out", str(out), "--quick", "--json", "--seed", "5",
                     "--only", "fig3", "--force")
    assert json.loads(cap.out)["figures"]["fig3"]["status"] == "computed"


def test_summary_text(tmp_path, capsys, tiny_quick):
    code, cap = _run(capsys, "--out", str(tmp_path), "--quick", "--only", "fig3")
    assert code == 0
    assert "exponent of R" in cap.out and "paper -1/2" in cap.out


def test_errors_are_one_line(tmp_path, capsys):
    code, cap = _run(capsys, "--out", str(tmp_path), "--only", "fig7")
    assert code == 2
    assert cap.err.startswith("schelling: error:") and "fig7" in cap.err
    assert cap.err.count("\n") == 1
    (tmp_path / "file").write_text("x")
    code, cap = _run(capsys, "--out", str(tmp_path / "file"), "--only", "fig3")
    assert code == 2 and "directory" in cap.err


def test_an_interrupted_run_resumes(tmp_path, monkeypatch, tiny_quick):
    from schelling import report

    original = fig3.compute

    def interrupted(**kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(fig3, "compute", interrupted)
    with pytest.raises(KeyboardInterrupt):
        report.reproduce(tmp_path, quick=True, seed=2, workers=1, progress=False)
    # fig1 and fig2 were saved as soon as they were computed; fig3 was not
    assert (tmp_path / "fig1.nc").exists() and (tmp_path / "fig2.nc").exists()
    assert not (tmp_path / "fig3.nc").exists()
    monkeypatch.setattr(fig3, "compute", original)
    result = report.reproduce(tmp_path, quick=True, seed=2, workers=1, progress=False)
    status = {f.name: f.status for f in result.figures}
    assert status == {"fig1": "reused", "fig2": "reused", "fig3": "computed",
                      "fig4": "computed", "phase": "computed", "stability": "computed"}


def test_figure_command_rebuilds_one_figure(tmp_path, capsys, tiny_quick):
    code = main(["figure", "stability", "--out", str(tmp_path), "--quick", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "computed" and out["name"] == "stability"
    assert {p.name for p in tmp_path.iterdir()} == {"stability.nc", "stability.png",
                                                     "stability.pdf"}
    assert main(["figure", "stability", "--out", str(tmp_path), "--quick", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "reused"
    # the same data as reproduce's: one figure rebuilt beside a report's
    assert load(tmp_path / "stability.nc").attrs["preset"] == "quick"
    assert main(["figure", "fig2", "--out", str(tmp_path), "--recompute"]) == 2
    assert "--recompute" in capsys.readouterr().err
    assert main(["figure", "fig7", "--out", str(tmp_path)]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_no_command_help_quotes_a_run_time():
    """Run times are measured (benchmarks/results) and quoted on the pages from there (the
    generated regions, tests/test_docs_numbers.py); the help of a command quotes none, so it
    cannot drift from them."""
    import re

    from schelling.cli import build_parser

    parsers = build_parser()
    duration = re.compile(r"\b\d+(?:\.\d+)?\s?(?:s|min|minutes?|seconds?|hours?)\b")
    quoted = {}
    for name, parser in parsers.commands.choices.items():
        text = " ".join(parser.format_help().split())
        if duration.search(text.replace("--t-max", "")):
            quoted[name] = duration.findall(text)
    assert not quoted, quoted
    assert duration.search("takes about 7 minutes")  # the check can fail
