"""The main job end to end on the paper preset with a reduced CTLL list: the HTML parses, every
number it shows in an 'ours' cell is read from the run's own files, every image exists."""

import base64
import json
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pytest

from aircdpr.cli import main


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.cells, self.imgs, self.links, self._cell, self.stack = [], [], [], None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag not in ("img", "meta", "br"):
            self.stack.append(tag)
        if tag == "td" and a.get("class") == "ours":
            self._cell = [a.get("data-source"), a.get("data-value"), ""]
        if tag == "img":
            self.imgs.append(a)
        if tag == "a":
            self.links.append(a.get("href"))

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"unbalanced </{tag}>"
        self.stack.pop()
        if tag == "td" and self._cell is not None:
            self.cells.append(tuple(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[2] += data


def _resolve(out: Path, source: str) -> float:
    fname, loc = source.split("#", 1)
    path = out / fname
    if fname.endswith(".json"):
        node = json.loads(path.read_text())
        for part in loc.split("."):
            node = node[int(part)] if isinstance(node, list) else node[part]
        return float(node)
    row, col = loc.split("/")
    df = pd.read_csv(path)
    if row.isdigit():
        return float(df.loc[int(row), col])
    return float(df.set_index(df.columns[0]).loc[row, col])


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    base = tmp_path_factory.mktemp("report")
    cfg = base / "design.toml"
    assert main(["init", str(cfg)]) == 0
    out = base / "results"
    code = main(["report", "--config", str(cfg), "--ctll-step", "500", "--cache-dir", str(base / "cache"),
                 "--out", str(out)])
    assert code == 0
    return out


def test_report_html_parses_and_numbers_come_from_files(report_dir):
    text = (report_dir / "report.html").read_text()
    p = _Collect()
    p.feed(text)
    p.close()
    assert p.stack == [] and len(p.cells) > 150
    for source, value, shown in p.cells:
        if shown.strip() == "not reached":
            continue
        truth = _resolve(report_dir, source)
        assert float(value) == pytest.approx(truth, rel=1e-12, abs=1e-12), source
        assert float(shown) == pytest.approx(truth, rel=2e-3, abs=1e-9), (source, shown, truth)
    sources = {s.split("#")[0] for s, _, _ in p.cells}
    assert {"table1.csv", "table2_exact.csv", "table4_designs.csv", "exhaustive/optimum.json",
            "ga/optimum.json", "reference_points.csv"} <= sources


def test_report_images_exist_and_are_embedded(report_dir):
    p = _Collect()
    p.feed((report_dir / "report.html").read_text())
    names = [img["data-file"] for img in p.imgs]
    assert {"figure10.png", "figure11.png", "figure12.png", "figure13.png", "figure14.png", "figure15.png",
            "ga/figure16.png", "nsga2/pareto.png"} <= set(names)
    for img in p.imgs:
        data = img["src"].split(",", 1)[1]
        assert base64.b64decode(data) == (report_dir / img["data-file"]).read_bytes()
    for href in p.links:
        assert (report_dir / href).exists(), href


def test_report_writes_every_step_file(report_dir):
    for f in ("table1.csv", "table2.csv", "table1_exact.csv", "table2_exact.csv", "model_comparison.csv",
              "map.csv", "map.nc", "reference_points.csv", "table4_designs.csv", "run.json",
              "exhaustive/optimum.json", "exhaustive/ranking.csv", "exhaustive/table4.csv",
              "ga/ga_history.csv", "nsga2/pareto.csv"):
        assert (report_dir / f).stat().st_size > 0, f
    run = json.loads((report_dir / "run.json").read_text())
    assert run["ctll_levels_N"] == [0.0, 500.0, 1000.0, 1500.0] and run["seeds"] == {"ga": 0, "nsga2": 0}
    assert run["preset_name"] == "my-design" and "numpy" in run["versions"]
    assert not list(report_dir.glob(".staging-*"))
    # the paper's design is the built-in config: its optimum is Table 4's
    opt = json.loads((report_dir / "exhaustive" / "optimum.json").read_text())
    assert opt["ctll_N"] == 500.0 and opt["center_m"] == [-3.4, 0.0, 4.3]


def test_bad_config_refused_before_any_work(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[robot]\npb_m = 0.8\nspan_z_m = 2\n')
    out = tmp_path / "never"
    assert main(["report", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "robot.span_z_m" in err and "bad.toml" in err
    assert not out.exists()
    cfg.write_text('[cable]\nyoungs_modulus_Pa = -1\n')
    assert main(["report", "--config", str(cfg), "--out", str(out)]) == 2
    assert "cable.youngs_modulus_Pa" in capsys.readouterr().err and not out.exists()


def test_init_refuses_to_overwrite(tmp_path, capsys):
    f = tmp_path / "a.toml"
    assert main(["init", str(f)]) == 0
    text = f.read_text()
    assert "pb_m = 0.8" in text and "youngs_modulus_Pa = 1.6e9" in text and "# D" in text
    assert main(["init", str(f)]) == 2
    assert "exists" in capsys.readouterr().err
