from __future__ import annotations

import json

import pytest

from schelling.cli import main
from schelling.figures import fig1, fig2, fig3, fig4
from schelling.results import load


@pytest.fixture
def tiny_quick(monkeypatch, tiny):
    """Make --quick mean the tiny test settings (and the Euler rho_c cheap)."""
    for mod in (fig1, fig2, fig3, fig4):
        monkeypatch.setattr(mod, "QUICK", tiny[mod.FIGURE])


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
    assert set(payload["figures"]) == {"fig1", "fig2", "fig3", "fig4"}
    assert all(f["status"] == "computed" for f in payload["figures"].values())
    for name in ("fig1", "fig2", "fig3", "fig4"):
        assert (out / f"{name}.png").stat().st_size > 0
        assert load(out / f"{name}.nc").attrs["figure"] == name
    assert (out / "report.md").read_text().count("0.079615") >= 1
    rows = {r["key"]: r for r in json.loads((out / "report.json").read_text())["rows"]}
    assert rows["R_exponent"]["paper"] == "-1/2"
    assert rows["growth_rate_linear"]["ours_value"] == 0.8
    assert payload["report"]["rows"] == json.loads((out / "report.json").read_text())["rows"]

    # same settings and seed: reused; another seed: the stochastic figures are recomputed
    code, cap = _run(capsys, "--out", str(out), "--quick", "--json", "--seed", "2",
                     "--only", "fig2,fig3")
    payload = json.loads(cap.out)
    assert {k: v["status"] for k, v in payload["figures"].items()} == {
        "fig2": "reused", "fig3": "reused"}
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
                      "fig4": "computed"}
