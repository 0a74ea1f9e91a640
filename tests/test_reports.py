import base64
import json
from html.parser import HTMLParser

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.app.cli import main
from tethercontrol.app.report import eigenvalue_figure, eigenvalue_sets
from tethercontrol.design.files import load_design
from tethercontrol.design.margins import design_report

# in one pytest-xdist worker (make test passes --dist loadgroup): the module's report (a CLI
# run) is made once
pytestmark = pytest.mark.xdist_group("reports")


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.images, self.tables = set(), {}, {}
        self._table = None
        self._row = None
        self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.images[a["id"]] = a["src"]
        if tag == "table":
            self._table = a.get("id")
            self.tables[self._table] = []
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = ""

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self._row.append(self._cell)
            self._cell = None
        elif tag == "tr":
            self.tables[self._table].append(self._row)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "paper-1km-two", "--out", str(out), "--orbits", "0.2"]) == 0
    parser = _Collect()
    parser.feed((out / "report.html").read_text(encoding="utf-8"))
    return parser


def test_every_section_and_figure_is_present(report):
    for section in ("parameters", "equilibria", "modes", "eigenvalues", "bode-taut-tension",
                    "bode-taut-reel-rate", "history"):
        assert section in report.ids
    for fig in ("fig-eigenvalues", "fig-bode-taut-tension", "fig-bode-taut-reel-rate", "fig-history"):
        src = report.images[fig]
        assert src.startswith("data:image/png;base64,")
        png = base64.b64decode(src.split(",", 1)[1])
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000  # embedded, not a link


def _sig(text):
    """Significant digits of a printed number."""
    mant = text.strip().lstrip("-").split("e")[0].replace(".", "").lstrip("0")
    return len(mant)


# a number printed to 5 significant figures is within half a unit of the 5th digit
FIVE = dict(rel=5.01e-5, abs=1e-300)


def _check_mode_rows(rows, mode_dicts):
    assert [r[0] for r in rows] == [m["name"] for m in mode_dicts]
    for r, m in zip(rows, mode_dicts, strict=True):
        for cell, key in ((r[2], "omega"), (r[3], "frequency_hz"), (r[4], "period_s"),
                          (r[6], "damping_ratio")):
            if m[key] is None:
                assert cell == "–"
                continue
            assert _sig(cell) <= 5
            assert float(cell) == pytest.approx(m[key], **FIVE)
        shape = [float(v) for v in r[8].split(",")]
        assert shape == pytest.approx([m["shape"][k] for k in ("alpha", "gamma", "l")], **FIVE)


def test_tables_equal_modes_json(report, capsys):
    assert main(["modes", "paper-1km-two", "--equilibrium", "all", "--json", "--branch-only"]) == 0
    data = json.loads(capsys.readouterr().out)
    eq_rows = {r[0]: r for r in report.tables["equilibria-table"][1:]}
    for eq in data["equilibria"]:
        row = eq_rows[eq["name"]]
        assert row[1] == ("yes" if eq["exists"] else "no")
        if not eq["exists"]:
            assert row[5] == eq["reason"]
            assert f"modes-{eq['name']}" not in report.tables
            # the branch alone, marked as such: the one-slack limit
            _check_mode_rows(report.tables[f"modes-{eq['name']}-branch-only"][1:],
                             eq["branch_only_modes"])
            continue
        tensions = [float(v) for v in row[4].split(",")]
        assert tensions == pytest.approx(eq["tensions_n"], rel=1e-11)
        _check_mode_rows(report.tables[f"modes-{eq['name']}"][1:], eq["modes"])


def _eigs(cell):
    out = []
    for item in cell.split("; "):
        if "±" in item:
            re_, im = item.split(" ± ")
            out += [complex(float(re_), float(im.rstrip("j"))), complex(float(re_), -float(im.rstrip("j")))]
        else:
            out.append(complex(float(item), 0.0))
    return np.array(out)


def _same_set(printed, exact, tol=5.01e-5):
    """Each exact eigenvalue has its printed one (5 significant figures per part; a round-off
    real part of an undamped mode may print as 0)."""
    printed = list(printed)
    assert len(printed) == len(exact)
    for y in exact:
        k = int(np.argmin([abs(x - y) for x in printed]))
        x = printed.pop(k)
        assert abs(x.real - y.real) <= tol * abs(y.real) + 1e-12 * max(1.0, abs(y))
        assert abs(x.imag - y.imag) <= tol * abs(y.imag) + 1e-12 * max(1.0, abs(y))


def test_eigenvalue_map_holds_actuated_and_closed_loop_models(report):
    s = tc.case("paper-1km-two")
    rows = {r[0]: r for r in report.tables["eigenvalues-table"][1:]}
    eq = tc.equilibrium(s, "taut")
    # actuated open loops: the linear models with tension and with reel-rate inputs
    for inputs, label in (("tension", "taut, tension inputs (open loop)"),
                          ("reel-rate", "taut, reel-rate inputs (open loop: the free modes, a "
                                        "zero per reel)")):
        w = np.linalg.eigvals(np.asarray(tc.linearize(s, eq, inputs=inputs).A))
        assert rows[label][1] == "open loop"
        _same_set(_eigs(rows[label][2]), w)
    # the shipped linear designs' closed loops: the eigenvalues `design --json` reports
    for name in ("rate-damping", "lqr-tension", "lqr-reel-rate"):
        cl = design_report(load_design(name), s)["closed_loop"]["eigenvalues"]
        _same_set(_eigs(rows[f"{name}, closed loop"][2]), np.array([complex(*e) for e in cl]))
    assert "onoff, closed loop" not in rows  # a switching law: no linear closed loop
    free = rows["slack-1, no inputs (branch only: cannot rest)"]
    assert free[1] == "free"
    assert any(abs(z.imag - 1.7320) < 1e-3 for z in _eigs(free[2]))  # the one-slack pitch


def test_eigenvalue_figure_draws_every_set_with_a_legend():
    s = tc.case("paper-100km-two")
    sets, notes = eigenvalue_sets(s)
    assert [st["group"] for st in sets].count("closed loop") == 3
    assert any("onoff" in n for n in notes)
    fig = eigenvalue_figure(s, sets)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == [st["label"] for st in sets]
    ax_all = fig.axes[0]
    for line, st in zip(ax_all.get_lines()[: len(sets)], sets, strict=True):
        upper = [z for z in st["eigenvalues"] if z.imag >= -1e-12]
        assert sorted(line.get_xdata()) == pytest.approx(sorted(z.real for z in upper))


def test_parameters_table_lists_every_tether(report):
    rows = report.tables["parameters-table"]
    assert sum(1 for r in rows if r[1] == "length_m" and r[0].startswith("tether")) == 2
    assert any(r[1] == "mass_kg" and float(r[2]) == 150.0 for r in rows)


def test_report_bad_case(tmp_path, capsys):
    assert main(["report", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown case" in capsys.readouterr().err


def test_parameters_table_lists_the_winches_the_air_and_the_faults():
    # the optional tables of a case appear in the report's parameters, as in the case file
    from tethercontrol.app.report import _parameter_rows
    from tethercontrol.problem.atmosphere import Atmosphere
    from tethercontrol.problem.faults import Fault

    s = tc.case("winch-100km-two")
    s = s.replace(faults=(Fault("tether-cut", 2, at_orbits=0.5),),
                  atmosphere=Atmosphere("exponential", density_kg_m3=1e-9,
                                        reference_altitude_m=2e5, scale_height_m=4e4))
    rows = {(r[0], r[1]): r[2] for r in _parameter_rows(s)}
    assert rows[("winch 2", "tension_min_n")] == "35"
    assert rows[("winch 1", "torque_max_n_m")] == "20"
    assert rows[("fault 1", "kind")] == "tether-cut" and rows[("fault 1", "at_orbits")] == "0.5"
    assert rows[("atmosphere", "scale_height_m")] == "40000"
    assert ("subsatellite", "drag_area_m2") in rows
