"""``maglev reproduce --quick`` end to end: files, report links, claims.json, atomicity."""

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from maglevkit.cli import main
from maglevkit.experiments import catalog, paper, reproduction
from maglevkit.experiments.claims import (
    CLAIM_IDS,
    NOT_JUDGED,
    NOT_REPRODUCED,
    PARTLY,
    REPRODUCED,
)


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key in ("src", "href"):
                self.links.append((tag, value))


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One quick run with --json; keeps its Reproduction so other tests can reuse it."""
    out = tmp_path_factory.mktemp("results")
    kept = {}
    real = reproduction.reproduce

    def keep(*args, **kwargs):
        kept["repro"] = real(*args, **kwargs)
        return kept["repro"]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(reproduction, "reproduce", keep)
        import contextlib
        import io

        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            status = main(["reproduce", "--quick", "--json", "--out", str(out)])
    return {"out": out, "status": status, "stdout": stdout.getvalue(),
            "stderr": stderr.getvalue(), "repro": kept["repro"]}


def test_run_succeeds_and_json_goes_to_stdout(quick):
    assert quick["status"] == 0
    printed = json.loads(quick["stdout"])
    assert printed == json.loads((quick["out"] / "claims.json").read_text())
    assert re.search(r"^\[1/\d+\] ", quick["stderr"], re.M)  # progress on stderr
    assert "| claim" in quick["stderr"]  # the table too, with --json


def test_claims_json_records_the_changed_specs(quick):
    import dataclasses

    from maglevkit.control.design import Specs
    from maglevkit.report.reproduction import RunInfo, claims_json

    repro = quick["repro"]
    specs = Specs(omega_n=6.0, pd_settling_time=0.2)
    changed = dataclasses.replace(repro, plan=dataclasses.replace(repro.plan, specs=specs))
    info = RunInfo("maglev reproduce --quick", None, None, True, 1.0)
    data = json.loads(json.dumps(claims_json(changed, info)))
    assert data["design_specs"] == {"pd_settling_time": 0.2, "omega_n": 6.0}


def test_claims_json_schema(quick):
    data = json.loads((quick["out"] / "claims.json").read_text())
    assert data["schema"] == "maglevkit.claims/2" and data["quick"] is True
    assert data["design_specs"] == {} and data["hold_band_mm"] == 0.1
    # every claim once, the TDC claims once per reading, side by side
    ids = [c["id"] for c in data["claims"]]
    assert list(dict.fromkeys(ids)) == list(CLAIM_IDS)
    for tdc_claim in ("tdc-range", "disturbance", "added-mass"):
        judged = [c for c in data["claims"] if c["id"] == tdc_claim]
        assert [c["controller"] for c in judged] == list(paper.TDC_READINGS)
        assert all(c["reading"] for c in judged)
    kinds = {c["id"]: c["kind"] for c in data["claims"]}
    assert kinds["pd-settling"] == "design-consistency" and kinds["pd-range"] == "evidence"
    verdicts = (REPRODUCED, PARTLY, NOT_REPRODUCED, NOT_JUDGED)
    for c in data["claims"]:
        assert {"id", "kind", "statement", "simulated", "verdict", "checks", "tolerance"} <= set(c)
        assert c["verdict"] in verdicts
        assert c["statement"] and c["simulated"] and c["checks"]
        for k in c["checks"]:
            assert k["status"] in ("pass", "fail", "not judged") and k["criterion"]
            assert k["role"] in ("statement", "number", "detail")
    for name in paper.ALL_CONTROLLERS:
        r = data["operating_range_mm"][name]
        assert set(r) >= {"low_mm", "high_mm", "low_open", "high_open", "held_mm", "swept_mm"}
        assert len(r["final_mm"]) == len(r["swept_mm"])
        if r["low_mm"] is not None:
            assert r["low_mm"] <= r["high_mm"] and r["low_mm"] in r["held_mm"]
            assert r["low_open"] == (r["low_mm"] == r["swept_mm"][0])
    assert data["tdc_readings"]["favoured"] in (None, *paper.TDC_READINGS)
    assert {row["variant"] for row in data["sensitivity"]} == {"ideal", "base"}
    assert data["not_judged"] == []  # --quick's sweep resolves its own edge tolerance
    for name, judged in data["tdc_alternatives"].items():
        assert name in catalog.APPENDIX_TDCS
        assert [c["id"] for c in judged] == ["tdc-range", "disturbance", "added-mass"]


def test_the_report_is_plain_text(quick):
    """No markup and no code names where a person is meant, in the HTML page."""
    page = (quick["out"] / "report.html").read_text()
    assert "`" not in page and "Rig.paper()" not in page
    body = page[page.index("<h2>") :]
    assert body.index("In one minute") < body.index("<table")  # words before tables


def test_report_names_only_figures_that_exist(quick):
    out = quick["out"]
    parser = _Links()
    parser.feed((out / "report.html").read_text())
    images = [v for tag, v in parser.links if tag == "img"]
    assert len(images) >= 8
    for _, link in parser.links:
        assert not re.match(r"^[a-z]+:", link) and not link.startswith("/"), link
        assert (out / link).is_file(), link
    md_images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", (out / "report.md").read_text())
    assert md_images == images
    for png in images:
        assert (out / png).with_suffix(".csv").is_file()


def _write_old(out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    old = {name: f"old {name}" for name in ("report.html", "report.md", "claims.json")}
    for name, text in old.items():
        (out / name).write_text(text)
    return old


def test_a_failing_run_leaves_earlier_results(quick, tmp_path, monkeypatch, capsys):
    import maglevkit.report.reproduction as report
    from maglevkit.report import figures

    out = tmp_path / "res"
    old = _write_old(out)
    monkeypatch.setattr(reproduction, "reproduce", lambda *a, **k: quick["repro"])
    monkeypatch.setattr(report, "section2_figures", lambda data, folder, root: [])
    real = figures.write_figure
    count = {"n": 0}

    def flaky(*args, **kwargs):
        count["n"] += 1
        if count["n"] == 3:
            raise OSError("disk full")
        return real(*args, **kwargs)

    monkeypatch.setattr(figures, "write_figure", flaky)
    with pytest.raises(OSError, match="disk full"):
        main(["reproduce", "--quick", "--out", str(out)])
    for name, text in old.items():
        assert (out / name).read_text() == text
    assert sorted(p.name for p in out.iterdir()) == sorted(old)  # no new figure, no staging

    monkeypatch.setattr(figures, "write_figure", real)
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| claim" in printed and "verdict" in printed
    assert json.loads((out / "claims.json").read_text())["schema"] == "maglevkit.claims/2"


def test_bad_rig_file(capsys, tmp_path):
    rig = tmp_path / "rig.toml"
    rig.write_text("mass = 1.0\n")
    assert main(["reproduce", "--quick", "--rig", str(rig), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "rig.toml" in err
