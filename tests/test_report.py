"""The ``report`` command: three renderings of one document, atomic folder writing, missing-section texts.

The study sizes are cut (fewer Monte Carlo draws and Sobol' runs) so the suite stays quick; the
numbers compared are those of the report itself, and the headline against the ``torque`` and
``breakaway`` commands computed on their own.
"""

import json
import re
from html import escape as html_escape
from html.parser import HTMLParser
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.reporting import review

runner = CliRunner()
ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
DEPLOY = str(ROOT / "configs" / "hinge_deploy.toml")
DATA = str(ROOT / "examples" / "hinge_synthetic.csv")
TRACE = str(ROOT / "examples" / "rig_trace.csv")


@pytest.fixture(autouse=True)
def small_studies(monkeypatch):
    monkeypatch.setattr(review, "UNCERTAINTY_DRAWS", 1024)
    monkeypatch.setattr(review, "SOBOL_BASE", 128)
    monkeypatch.setattr(review, "SOBOL_BOOTSTRAP", 20)


def run(*argv):
    return runner.invoke(app, [str(a) for a in argv])


class Cells(HTMLParser):
    """Every element with a data-key (its text and data-value), and the text of every table cell."""

    def __init__(self):
        super().__init__()
        self.keyed, self.cells, self._open = {}, [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self._open.append((tag, a, []))

    def handle_endtag(self, tag):
        while self._open:
            t, a, text = self._open.pop()
            s = "".join(text)
            if self._open:
                self._open[-1][2].append(s)
            if "data-key" in a:
                self.keyed[a["data-key"]] = (s, a.get("data-value"))
            if t in ("td", "th"):
                self.cells.append(s)
            if t == tag:
                break

    def handle_data(self, data):
        if self._open:
            self._open[-1][2].append(data)


def parse_html(path):
    p = Cells()
    p.feed(Path(path).read_text())
    return p


def rounds_to(text: str, v: float) -> bool:
    """Is ``text`` the value ``v`` rounded to the digits it shows?"""
    mant, _, exp = text.partition("e")
    decimals = len(mant.partition(".")[2])
    tol = 0.5 * 10.0 ** (-decimals) * 10.0 ** int(exp or 0)
    return abs(float(text) - v) <= tol * (1 + 1e-9)


def leftovers(parent: Path, name: str):
    return [p for p in parent.iterdir() if p.name.startswith(f".{name}.")]


@pytest.fixture
def built(full_report):
    return full_report


def test_report_writes_three_renderings(built):
    out, r = built
    assert sorted(p.name for p in out.iterdir()) == ["img", "index.html", "report.json", "report.md"]
    doc = json.loads((out / "report.json").read_text())
    figs = [f["file"] for s in doc["sections"] for f in s["figures"]]
    assert sorted(figs) == sorted(p.name for p in (out / "img").iterdir())
    # with data and a trace: compare, diagnose, fit and the loop are all there
    assert {"compare.png", "diagnose.png", "fit.png", "loop.png", "margin.png", "uncertainty.png",
            "sensitivity.png", "map.png", "sweep_angle.png", "sweep_preload.png"} <= set(figs)
    html = (out / "index.html").read_text()
    assert html.count("data:image/png;base64,") == len(figs)
    assert not re.search(r"""(src|href)=["'](?!data:|#)""", html), "an external reference in the page"
    assert "http://" not in html and "https://" not in html
    md = (out / "report.md").read_text()
    for f in figs:
        assert f"](img/{f})" in md
    assert "report: " in r.stderr  # progress


def test_every_number_is_the_same_in_html_md_and_json(built):
    out, _ = built
    doc = json.loads((out / "report.json").read_text())
    page = parse_html(out / "index.html")
    md = (out / "report.md").read_text()
    md_cells = {c.strip().replace("\\|", "|") for line in md.splitlines() if line.startswith("|")
                for c in re.split(r"(?<!\\)\|", line)[1:-1]}
    html_cells = set(page.cells)
    n = 0
    for s in doc["sections"]:
        for t in s["tables"]:
            for row in t["rows"]:
                for c in row:
                    text = c["t"] if isinstance(c, dict) else str(c)
                    assert text in html_cells, text
                    assert text.replace("\n", " ") in md_cells, text
                    if isinstance(c, dict) and isinstance(c["v"], float):
                        n += 1
                        if re.fullmatch(r"[-+]?[0-9.]+(e[-+]?\d+)?( \S+)?", text):
                            assert rounds_to(text.split()[0], c["v"]), (text, c["v"])
    assert n > 100
    # the headline cards: same text in the page and in report.json, and the numbers behind them
    for card in doc["headline"]:
        for c in card["cells"]:
            if c.get("key"):
                text, value = page.keyed[c["key"]]
                assert text == c["t"]
                if c["v"] is not None:
                    assert float(value) == c["v"]
                    assert c["v"] == doc["numbers"]["headline"][c["key"]]


def test_headline_equals_the_single_commands(built):
    out, _ = built
    doc = json.loads((out / "report.json").read_text())
    h = doc["numbers"]["headline"]
    t = json.loads(run("torque", DEPLOY, "--json").stdout)
    b = json.loads(run("breakaway", DEPLOY, "--json").stdout)
    assert h["torque_Nm"] == pytest.approx(t["torque_Nm"], rel=1e-12)
    assert h["torque_ozin"] == pytest.approx(t["torque_ozin"], rel=1e-12)
    assert h["breakaway_deg"] == pytest.approx(b["predicted_angle_deg"], rel=1e-12)
    assert h["gapping_load_N"] == pytest.approx(t["design"]["gapping_load_N"], rel=1e-12)
    assert h["pair_axial_stiffness_N_per_um"] == pytest.approx(t["design"]["stiffness"]["pair_axial_N_per_um"],
                                                               rel=1e-12)
    m = json.loads(run("margin", DEPLOY, "--json").stdout)  # the report runs margin at its defaults
    assert h["margin_min"] == pytest.approx(m["min_margin"], rel=1e-12)
    assert h["margin_passed"] == m["passed"]
    cards = {c["label"]: c for c in doc["headline"]}
    assert cards["Friction torque"]["cells"][0]["t"] == f"{t['torque_Nm']:.4g} N·m"


def test_measurement_section_says_the_verdict_and_the_fit(built):
    out, _ = built
    doc = json.loads((out / "report.json").read_text())
    m = next(s for s in doc["sections"] if s["id"] == "measurements")
    assert m["available"] and not m["missing"]
    d = json.loads(run("diagnose", DEPLOY, DATA, "--sigma", "2%", "--json").stdout)
    assert m["verdict"]["text"] == d["verdict"]["message"]
    nums = doc["numbers"]["measurements"]
    assert nums["rmse_after_Nm"] < nums["rmse_before_Nm"]
    assert set(nums["fit_with"]) >= {d["verdict"]["effect"]}
    assert nums["loop"]["cycles"] > 0


def test_missing_sections_say_what_to_add(tmp_path):
    out = tmp_path / "r"
    r = run("report", "-o", out, "--quiet")  # the built-in Table 1: no [uncertainty], [drive], [limits], data
    assert r.exit_code == 0, r.stderr
    doc = json.loads((out / "report.json").read_text())
    by = {s["id"]: s for s in doc["sections"]}
    assert not by["how_sure"]["available"] and "[uncertainty]" in by["how_sure"]["missing"][0]
    assert not by["measurements"]["available"] and "--data" in by["measurements"]["missing"][0]
    head = " ".join(by["headline"]["missing"])
    assert "[drive]" in head and "[limits]" in head
    assert any("[limits]" in t for t in by["trades"]["missing"])
    html = (out / "index.html").read_text()
    md = (out / "report.md").read_text()
    for s in by.values():
        for text in s["missing"]:
            assert text in md and html_escape(text) in html
    assert [f["file"] for f in by["how_sure"]["figures"]] == []


def test_quiet_silences_progress(tmp_path, built):
    assert "report: uncertainty and sensitivity" in built[1].stderr  # progress, without --quiet
    r = run("report", "-o", tmp_path / "a", "--quiet")
    assert r.exit_code == 0, r.stderr
    assert r.stderr == ""


def test_existing_folder_is_refused_without_force(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    r = run("report", HINGE, "-o", out, "--quiet")
    assert r.exit_code == 2
    assert "already exists" in r.stderr and "--force" in r.stderr
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    r = run("report", HINGE, "-o", out, "--quiet", "--force")
    assert r.exit_code == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["img", "index.html", "report.json", "report.md"]
    assert leftovers(tmp_path, "out") == []


def test_a_bad_data_file_leaves_nothing(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("axial_preload_N,speed\n40,1\n")
    out = tmp_path / "out"
    r = run("report", HINGE, "--data", bad, "-o", out, "--quiet")
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    assert "bad.csv" in r.stderr
    assert not out.exists() and leftovers(tmp_path, "out") == []
    # with --force over an old report, the old one stays whole
    out.mkdir()
    (out / "index.html").write_text("old")
    r = run("report", HINGE, "--data", bad, "-o", out, "--quiet", "--force")
    assert r.exit_code == 2
    assert (out / "index.html").read_text() == "old" and leftovers(tmp_path, "out") == []


def test_a_failure_while_writing_leaves_nothing(tmp_path, monkeypatch):
    from bearingtrade.reporting import plots_review

    def boom(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(plots_review, "plot_breakdown", boom)
    out = tmp_path / "out"
    r = run("report", "-o", out, "--quiet")
    assert r.exit_code != 0
    assert not out.exists() and leftovers(tmp_path, "out") == []


def test_refuses_to_delete_its_own_inputs(tmp_path):
    folder = tmp_path / "work"
    folder.mkdir()
    joint = folder / "j.toml"
    joint.write_text(Path(HINGE).read_text())
    r = run("report", joint, "-o", folder, "--force", "--quiet")
    assert r.exit_code == 2 and "j.toml" in r.stderr
    assert joint.exists()
    f = tmp_path / "file"
    f.write_text("x")
    r = run("report", HINGE, "-o", f, "--force", "--quiet")
    assert r.exit_code == 2 and "not a folder" in r.stderr
    r = run("report", HINGE, "-o", tmp_path / "nope" / "out", "--quiet")
    assert r.exit_code == 2 and "does not exist" in r.stderr


def test_fmt_is_four_significant_figures():
    assert review.fmt(0.0038251234) == "0.003825"
    assert review.fmt(4.4763e-05) == "4.476e-05"
    assert review.fmt(311.08) == "311.1"
    assert review.fmt(24) == "24"
    assert review.fmt(None) == "-" and review.fmt(float("nan")) == "-"


def test_limits_give_the_allowable_and_the_constraint_boundaries(tmp_path):
    out = tmp_path / "r"
    r = run("report", ROOT / "examples" / "hinge_design.toml", "-o", out, "--quiet")
    assert r.exit_code == 0, r.stderr
    doc = json.loads((out / "report.json").read_text())
    h = doc["numbers"]["headline"]
    t = json.loads(run("torque", ROOT / "examples" / "hinge_design.toml", "--json").stdout)
    stress = next(c for c in t["design"]["checks"] if c["name"] == "contact_stress")
    assert h["stress_allowable_MPa"] == pytest.approx(stress["limit"] / 1e6, rel=1e-12)
    assert h["stress_passes"] is stress["passes"]
    card = next(c for c in doc["headline"] if c["label"].startswith("Contact stress"))
    assert card["status"] == ("pass" if stress["passes"] else "FAIL")
    by = {s["id"]: s for s in doc["sections"]}
    assert by["trades"]["missing"] == []
    assert any(t["title"].startswith("Design limits") for t in by["headline"]["tables"])
    ridge = doc["numbers"]["trades"]["ridge"]
    assert all("constrained_optimum_angle_deg" in row for row in ridge)
    assert not any("[limits]" in m for m in by["headline"]["missing"])
