import base64
import json
from html.parser import HTMLParser

import pytest

from tethercontrol.cli import main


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


def test_tables_equal_modes_json(report, capsys):
    assert main(["modes", "paper-1km-two", "--equilibrium", "all", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    eq_rows = {r[0]: r for r in report.tables["equilibria-table"][1:]}
    for eq in data["equilibria"]:
        row = eq_rows[eq["name"]]
        assert row[1] == ("yes" if eq["exists"] else "no")
        if not eq["exists"]:
            assert row[5] == eq["reason"]
            assert f"modes-{eq['name']}" not in report.tables
            continue
        tensions = [float(v) for v in row[4].split(",")]
        assert tensions == pytest.approx(eq["tensions_n"], rel=1e-11)
        rows = report.tables[f"modes-{eq['name']}"][1:]
        assert [r[0] for r in rows] == [m["name"] for m in eq["modes"]]
        for r, m in zip(rows, eq["modes"], strict=True):
            assert float(r[2]) == pytest.approx(m["omega"], rel=1e-11)
            assert float(r[3]) == pytest.approx(m["frequency_hz"], rel=1e-11)
            assert float(r[4]) == pytest.approx(m["period_s"], rel=1e-11)
            assert float(r[6]) == pytest.approx(m["damping_ratio"], abs=1e-12)
            shape = [float(v) for v in r[8].split(",")]
            assert shape == pytest.approx([m["shape"][k] for k in ("alpha", "gamma", "l")],
                                          rel=1e-11, abs=1e-300)


def test_parameters_table_lists_every_tether(report):
    rows = report.tables["parameters-table"]
    assert sum(1 for r in rows if r[1] == "length_m" and r[0].startswith("tether")) == 2
    assert any(r[1] == "mass_kg" and float(r[2]) == 150.0 for r in rows)


def test_report_bad_case(tmp_path, capsys):
    assert main(["report", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown case" in capsys.readouterr().err
