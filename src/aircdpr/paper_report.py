"""The main job: reproduce the whole paper into one self-contained HTML report.

:func:`run_report` runs the cable study, the maps, the reference-point sweep and the three
optimisers, writes every CSV / PNG / NetCDF file under the output folder and then renders
``report.html`` *from those files* (every number in an "ours" cell carries a ``data-source``
attribute naming the file and the entry it was read from, so a test can check it).
"""

from __future__ import annotations

import base64
import html
import json
import platform
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__, design, paper_values
from .params import Params, load_params
from .report import (reference_sweep, reproduce_cable, write_json, write_maps, write_optimum,
                     _write_csv)
from .workspace import evaluate_points, interception_space, workspace_grid, workspace_map

__all__ = ["run_report", "ReportSteps", "INTERPRETATIONS"]

INTERPRETATIONS = [
    ("robot.pb_m = 0.8 m", "fitted",
     "|PB| is not printed in the paper. 0.8 m reproduces E = 0.124 m and 0.021 m at the two designs "
     "of Table 4; 0.79-0.83 m fits both (NOTES.md)."),
    ("rod_fit.mw_direction = physical", "interpreted",
     "(A5) prints M_w along (0, sin b, +cos b); the moment of forces in the plane of x and the rod is "
     "normal to it, (0, sin b, -cos b). Both agree on y = 0, where all published numbers lie."),
    ("objective safety term S*/S", "interpreted",
     "Eq. (14) prints S/S*; the paper's own fitness 0.432 is 0.4 E/E* + 0.2 P/P* + 0.4 S*/S."),
    ("analysis.power_kinematics", "interpreted",
     "Eq. (13) cable speeds: 'b_with_p' (v_i = e_i . v_P) reproduces 389 W and 146.5 W; the exact "
     "kinematics of B ('exact', the default) give about 2.5 % less."),
    ("error procedure", "interpreted",
     "Inverse step without the rod loads (straight cables, minimum 2-norm tensions >= CTLL), forward "
     "step with gravity, M_w and the full cable model: what reproduces the paper's errors."),
    ("Section 4.1 cable", "interpreted",
     "density 5.16 kg/m^3 read as 5160 kg/m^3; air density (not printed) 1.2 kg/m^3; airflow "
     "horizontal and normal to C0; p1..p6 at L0/6 ... L0 (NOTES.md)."),
    ("rod loads at other flows", "assumed",
     "F_w and M_w scale with the dynamic pressure rho v^2 relative to the fit's 80 m/s, 0.9096 kg/m^3."),
]


@dataclass
class ReportSteps:
    """What the report runs; reduced settings make a quick run (tests, CI)."""

    ctll_levels_N: list[float] | None = None
    ga_seed: int = 0
    nsga2_seed: int = 0
    ga_generations: int = 30
    nsga2_generations: int = 100
    sensitivity: bool = True
    cache_dir: Path | None = None
    use_cache: bool = True
    timings: dict = field(default_factory=dict)


def _progress_noop(*_a, **_k):
    return None


def run_report(params: Params, out: Path, steps: ReportSteps | None = None, progress=None,
               source: str = "preset 'paper'") -> Path:
    """Run every step and write ``out/report.html`` plus all files. Returns the HTML path.

    ``progress(step_name, done, total)`` is called as steps advance.
    """
    steps = steps or ReportSteps()
    progress = progress or _progress_noop
    params.require("robot", "rod_fit", "workspace", "analysis", "design")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    levels = [float(c) for c in (steps.ctll_levels_N or params.analysis.ctll_levels_N)]
    p = params.replace(**{"analysis.ctll_levels_N": levels})
    timings = steps.timings

    def step(name, fn):
        t0 = time.perf_counter()
        progress(name, 0, 1)
        r = fn()
        timings[name] = time.perf_counter() - t0
        progress(name, 1, 1)
        return r

    cable_params = params if params.cable_test is not None else load_params("paper-cable-test")
    step("cable study (Tables 1-2, Figures 10-11)", lambda: reproduce_cable(cable_params, out))

    grid = workspace_grid(p)
    maps = []

    def run_maps():
        for i, c in enumerate(levels):
            maps.extend(workspace_map(p, [c], grid=grid))
            progress("maps", i + 1, len(levels))
        return maps
    t0 = time.perf_counter()
    run_maps()
    timings["maps (Figures 12, 15)"] = time.perf_counter() - t0
    sweep = step("reference points (Figure 13)", lambda: reference_sweep(p, maps=maps))
    # also reference_points.csv (plateau at 3/5/7 %, levelled_off, plateau_note)
    step("map files and Figures 12-15", lambda: write_maps(p, maps, out, sweep=sweep))

    db = step("design database", lambda: design.design_database(p, levels, cache_dir=steps.cache_dir,
                                                                  use_cache=steps.use_cache, maps=maps))
    obj = design.objective(p)
    ex = design.exhaustive(db, obj)
    rows = step("sensitivity", lambda: design.sensitivity(p, levels, cache_dir=steps.cache_dir,
                                                          use_cache=steps.use_cache, database=db)) if steps.sensitivity else None
    for name, res in (("exhaustive", ex),
                      ("ga", step("genetic algorithm", lambda: design.genetic(
                          db, obj, seed=steps.ga_seed, generations=steps.ga_generations))),
                      ("nsga2", step("NSGA-II + TOPSIS", lambda: design.nsga2(
                          db, obj, seed=steps.nsga2_seed, generations=steps.nsga2_generations)))):
        sub = out / name
        sub.mkdir(exist_ok=True)
        write_optimum(res, db, obj, sub, rows if name == "exhaustive" else None, ex)

    # E and P of both Table 4 designs under both power definitions
    designs = []
    for label, pv in paper_values.TABLE4.items():
        pts = interception_space(pv["center_m"], p)
        for kin in ("exact", "b_with_p"):
            r = evaluate_points(pts, pv["ctll_N"], p, kinematics=kin)
            designs.append({"design": label, "power_kinematics": kin, "ctll_N": pv["ctll_N"],
                            "cx_m": pv["center_m"][0], "cy_m": pv["center_m"][1], "cz_m": pv["center_m"][2],
                            "E_m": float(r.error_m.mean()), "P_W": float(r.power_W.mean()),
                            "all_converged": bool(r.valid.all())})
    _write_csv(pd.DataFrame(designs), out / "table4_designs.csv")
    timings["total"] = time.perf_counter() - t_start
    meta = {"aircdpr": __version__, "source": source, "preset_name": params.name, "timings_s": timings,
            "seeds": {"ga": steps.ga_seed, "nsga2": steps.nsga2_seed}, "ctll_levels_N": levels,
            "versions": _versions(), "generated": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
            "database_from_cache": db.from_cache, "failed_points": int(sum((~m.valid).sum() for m in maps)),
            "cable_study_parameters": "the run's own [cable_test] section" if params.cable_test is not None
            else "preset 'paper-cable-test' (the Section 4.1 cable; the design's parameters have no [cable_test])"}
    write_json(out / "run.json", meta)
    progress("HTML", 0, 1)
    path = render_html(out, p)
    progress("HTML", 1, 1)
    return path


def _versions() -> dict:
    out = {"python": platform.python_version(), "machine": platform.machine()}
    for pkg in ("numpy", "scipy", "pandas", "matplotlib", "pymoo", "xarray", "pydantic"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


# ---------------------------------------------------------------- HTML

def _fmt(x, digits=4) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "n/a"
    return f"{x:.{digits}g}"


def _ours(value, source: str, digits=4) -> str:
    return f'<td class="ours" data-source="{html.escape(source)}" data-value="{value!r}">{_fmt(value, digits)}</td>'


def _dev(ours, paper, pct=True) -> str:
    if paper in (None, 0) or ours is None or not np.isfinite(ours):
        d = ours - paper if (ours is not None and paper is not None) else None
        return f'<td class="dev">{_fmt(d, 3) if d is not None else "n/a"}</td>'
    d = 100 * (ours - paper) / paper
    return f'<td class="dev">{0.0 if abs(d) < 0.005 else d:+.2f} %</td>'


def _img(out: Path, name: str, caption: str) -> str:
    data = base64.b64encode((out / name).read_bytes()).decode()
    return (f'<figure><img data-file="{html.escape(name)}" alt="{html.escape(caption)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{html.escape(caption)} '
            f'(<a href="{html.escape(name)}">{html.escape(name)}</a>)</figcaption></figure>')


def _cable_table(title, paper, ours, exact, stem, xcol, xlabel, col, relative: bool) -> str:
    """A published table in long form: per configuration, rows paper / ours / exact model / dev."""
    h = [f"<h3>{title}</h3><table><tr><th>config</th><th>{xlabel}</th><th></th>"
         + "".join(f"<th>p{i}</th>" for i in range(1, 7)) + "</tr>"]
    for cfg, prow in paper.items():
        if cfg not in ours.index:
            continue
        vals = [float(ours.loc[cfg, col.format(i=i)]) for i in range(1, 7)]
        x = _ours(float(ours.loc[cfg, xcol]), f"{stem}.csv#{cfg}/{xcol}").replace("<td", "<td rowspan='4'", 1)
        h.append(f"<tr><td class='txt' rowspan='4'>{cfg}</td>{x}"
                 "<td class='txt'>paper</td>" + "".join(f"<td>{v:g}</td>" for v in prow) + "</tr>")
        h.append("<tr><td class='txt'>ours</td>" + "".join(
            _ours(v, f"{stem}.csv#{cfg}/{col.format(i=i)}") for i, v in enumerate(vals, 1)) + "</tr>")
        h.append("<tr><td class='txt'>exact model</td>" + "".join(
            _ours(float(exact.loc[cfg, col.format(i=i)]), f"{stem}_exact.csv#{cfg}/{col.format(i=i)}")
            for i in range(1, 7)) + "</tr>")
        devs = [(_dev(v, pv) if relative else f'<td class="dev">{v - pv:+.3f}</td>') for v, pv in zip(vals, prow)]
        h.append("<tr><td class='txt'>dev" + ("" if relative else " (m)") + "</td>" + "".join(devs) + "</tr>")
    return "".join(h) + "</table>"


def _flatten(tree, prefix=""):
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, key + ".")
        else:
            yield key, v


def render_html(out: Path, params: Params) -> Path:
    """Render ``report.html`` from the files of a run in ``out``."""
    out = Path(out)
    meta = json.loads((out / "run.json").read_text())
    t1 = pd.read_csv(out / "table1.csv").set_index("configuration")
    t1x = pd.read_csv(out / "table1_exact.csv").set_index("configuration")
    t2 = pd.read_csv(out / "table2.csv").set_index("configuration")
    t2x = pd.read_csv(out / "table2_exact.csv").set_index("configuration")
    opt = {m: json.loads((out / m / "optimum.json").read_text()) for m in ("exhaustive", "ga", "nsga2")}
    designs = pd.read_csv(out / "table4_designs.csv")
    refs = pd.read_csv(out / "reference_points.csv")
    h = []
    h.append("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             "<title>aircdpr report</title><style>"
             "body{font-family:Georgia,serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
             "table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}"
             "td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}"
             "td.ours{background:#eef6ee}td.dev{color:#555}td.txt{text-align:left}"
             "figure{margin:1em 0}img{max-width:100%;width:780px}figcaption{font-size:0.85em;color:#444}"
             "</style></head><body>")
    h.append("<h1>aircdpr: UAV aerial recovery CDPR, the paper reproduced</h1>")
    h.append(f"<p>Parameters: {html.escape(meta['source'])} (name <code>{html.escape(meta['preset_name'])}</code>). "
             f"Generated {html.escape(meta['generated'])} in {meta['timings_s']['total']:.1f} s; "
             f"aircdpr {html.escape(meta['aircdpr'])}; seeds: GA {meta['seeds']['ga']}, NSGA-II "
             f"{meta['seeds']['nsga2']}; CTLL levels {', '.join(f'{c:g}' for c in meta['ctll_levels_N'])} N; "
             f"failed grid points: {meta['failed_points']}. Green cells are ours, computed in this run and read "
             "back from the files beside this page.</p>")

    # Table 1
    h.append("<h2>Cable model (Section 4.1)</h2>"
             f"<p>Parameters of the cable study: {html.escape(meta['cable_study_parameters'])}.</p>")
    h.append(_cable_table("Table 1: relative scale d<sup>1j</sup>/d<sup>01</sup> (%)", paper_values.TABLE1_PCT,
                          t1, t1x, "table1", "v_mps", "v (m/s)", "p{i}", relative=True))
    h.append(_cable_table("Table 2: distance of p1..p6 from C0 (m)", paper_values.TABLE2_M,
                          t2, t2x, "table2", "tension_kN", "|t_B| (kN)", "p{i}_m", relative=False))
    h.append(_img(out, "figure10.png", "Figure 10: cable configurations for different airflow velocities"))
    h.append(_img(out, "figure11.png", "Figure 11: cable configurations under different tensions"))
    h.append(_img(out, "figure_model_comparison.png",
                  "Where Eq. (7) holds: closed form vs exact (no small-bending approximation)"))

    # statics
    h.append("<h2>Error and power (Section 4.2)</h2><h3>E and P at the two designs of Table 4</h3>"
             "<table><tr><th>design</th><th>power kinematics</th><th>E paper (m)</th><th>E ours</th><th>dev</th>"
             "<th>P paper (W)</th><th>P ours</th><th>dev</th></tr>")
    for i, row in designs.iterrows():
        pv = paper_values.TABLE4[row.design]
        h.append(f"<tr><td class='txt'>{row.design} ({row.ctll_N:g} N, ({row.cx_m:g}, {row.cy_m:g}, {row.cz_m:g}))</td>"
                 f"<td class='txt'>{row.power_kinematics}</td><td>{pv['E_m']:g}</td>"
                 + _ours(float(row.E_m), f"table4_designs.csv#{i}/E_m") + _dev(float(row.E_m), pv["E_m"])
                 + f"<td>{pv['P_W']:g}</td>" + _ours(float(row.P_W), f"table4_designs.csv#{i}/P_W")
                 + _dev(float(row.P_W), pv["P_W"]) + "</tr>")
    rule = html.escape(str(refs.plateau_rule.iloc[0])) if "plateau_rule" in refs else ""
    h.append("</table><h3>CTLL at which the error levels off (Figure 13)</h3>"
             f"<p>Rule (the paper states none): {rule}. The result moves with the band (3 %, 7 % columns) "
             "and with the level spacing and the highest level.</p><table><tr><th>point</th>"
             "<th>paper (N)</th><th>ours (N)</th><th>dev (N)</th><th>3 % band (N)</th><th>7 % band (N)</th>"
             "<th>levelled off within the range</th></tr>")
    for name, pv in paper_values.ERROR_PLATEAU_CTLL_N.items():
        sub = refs[refs.point == name]
        if sub.empty:  # a configuration with other reference points
            continue
        idx = int(sub.index[0])
        extra = "".join(_ours(float(sub[c].iloc[0]), f"reference_points.csv#{idx}/{c}")
                        for c in ("plateau_3pct_ctll_N", "plateau_7pct_ctll_N"))
        note = str(sub.plateau_note.fillna("").iloc[0])
        level = ("yes" if bool(sub.levelled_off.iloc[0]) else "<b>no</b>") + (f": {html.escape(note)}" if note else "")
        h.append(f"<tr><td class='txt'>{name}</td><td>{pv:g}</td>"
                 + _ours(float(sub.plateau_ctll_N.iloc[0]), f"reference_points.csv#{idx}/plateau_ctll_N")
                 + f'<td class="dev">{float(sub.plateau_ctll_N.iloc[0]) - pv:+g}</td>' + extra
                 + f"<td class='txt'>{level}</td></tr>")
    h.append("</table>")
    for f, cap in (("figure12.png", "Figure 12: position error distribution under different CTLL"),
                   ("figure13.png", "Figure 13: errors and cable tensions vs CTLL at C1, C2, C3"),
                   ("figure14.png", "Figure 14: moments on the telescopic rod"),
                   ("figure15.png", "Figure 15: power consumption distribution under different CTLL")):
        h.append(_img(out, f, cap))

    # optimisation
    ex = opt["exhaustive"]
    h.append("<h2>Design optimisation (Section 5)</h2><h3>Table 4 and the objective</h3><table><tr><th>quantity</th>"
             "<th>paper</th><th>ours (exhaustive)</th><th>dev</th></tr>")
    T4 = paper_values.TABLE4
    rows = [("E* (m), initial design", T4["initial"]["E_m"], ex["initial"]["E_m"], "exhaustive/optimum.json#initial.E_m"),
            ("P* (W), initial design", T4["initial"]["P_W"], ex["initial"]["P_W"], "exhaustive/optimum.json#initial.P_W"),
            ("optimal CTLL (N)", T4["optimal"]["ctll_N"], ex["ctll_N"], "exhaustive/optimum.json#ctll_N"),
            ("optimal c_x (m)", T4["optimal"]["center_m"][0], ex["center_m"][0], "exhaustive/optimum.json#center_m.0"),
            ("optimal c_y (m)", T4["optimal"]["center_m"][1], ex["center_m"][1], "exhaustive/optimum.json#center_m.1"),
            ("optimal c_z (m)", T4["optimal"]["center_m"][2], ex["center_m"][2], "exhaustive/optimum.json#center_m.2"),
            ("objective OBJ", T4["optimal"]["objective"], ex["objective"], "exhaustive/optimum.json#objective"),
            ("E at the optimum (m)", T4["optimal"]["E_m"], ex["E_m"], "exhaustive/optimum.json#E_m"),
            ("P at the optimum (W)", T4["optimal"]["P_W"], ex["P_W"], "exhaustive/optimum.json#P_W"),
            ("E reduction (%)", paper_values.IMPROVEMENT["E_pct"], ex["improvement_pct"]["E"], "exhaustive/optimum.json#improvement_pct.E"),
            ("P reduction (%)", paper_values.IMPROVEMENT["P_pct"], ex["improvement_pct"]["P"], "exhaustive/optimum.json#improvement_pct.P"),
            ("safety gain (m)", paper_values.IMPROVEMENT["safety_gain_m"], ex["safety_gain_m"], "exhaustive/optimum.json#safety_gain_m")]
    for label, pv, ov, src in rows:
        h.append(f"<tr><td class='txt'>{label}</td><td>{pv:g}</td>{_ours(ov, src)}{_dev(ov, pv)}</tr>")
    h.append("</table>")
    h.append(f"<p>Power kinematics used for the optimisation: <code>{html.escape(params.analysis.power_kinematics)}</code>. "
             f"Top-10 spread of the objective: {_fmt(ex['info']['top10_spread_pct'], 3)} % (the optimum is firm "
             "only where its neighbours are worse by more than the model's uncertainty).</p>")
    ga = opt["ga"]
    gen = ga["info"].get("reached_exhaustive_optimum_at_generation")
    h.append("<h3>Genetic algorithm (Figure 16)</h3><table><tr><th>quantity</th><th>paper</th><th>ours</th></tr>"
             f"<tr><td class='txt'>final fitness</td><td>{T4['optimal']['objective']:g}</td>{_ours(ga['objective'], 'ga/optimum.json#objective')}</tr>"
             f"<tr><td class='txt'>generation reaching the optimum</td><td>{paper_values.GA_CONVERGENCE_GENERATIONS}</td>"
             + (_ours(float(gen), 'ga/optimum.json#info.reached_exhaustive_optimum_at_generation') if gen is not None
                else "<td class='ours'>not reached</td>") + "</tr></table>")
    h.append(_img(out / "ga", "figure16.png", "Figure 16: convergence of the GA").replace('data-file="', 'data-file="ga/').replace('href="', 'href="ga/'))
    nz = opt["nsga2"]
    h.append("<h3>Pareto front and TOPSIS (beyond the paper)</h3>"
             f"<p>NSGA-II front: {nz['info']['front_size']} designs (exact front of the discrete space: "
             f"{nz['info']['exact_front_size']}). TOPSIS with weights {nz['weights']} picks CTLL "
             f"{_fmt(nz['ctll_N'])} N at ({', '.join(_fmt(c) for c in nz['center_m'])}), OBJ {_fmt(nz['objective'])}.</p>")
    h.append(_img(out / "nsga2", "pareto.png", "Pareto front of (E, P, -S)").replace('data-file="', 'data-file="nsga2/').replace('href="', 'href="nsga2/'))
    if "sensitivity" in ex:
        h.append("<h3>How the optimum moves (+-10 %)</h3><table><tr><th>case</th><th>CTLL (N)</th><th>centre (m)</th>"
                 "<th>OBJ</th><th>top-10 spread (%)</th></tr>")
        for j, r in enumerate(ex["sensitivity"]):
            h.append(f"<tr><td class='txt'>{html.escape(r['case'])}</td>{_ours(r['ctll_N'], f'exhaustive/optimum.json#sensitivity.{j}.ctll_N')}"
                     f"<td>({', '.join(_fmt(c) for c in r['center_m'])})</td>{_ours(r['objective'], f'exhaustive/optimum.json#sensitivity.{j}.objective')}"
                     f"<td>{_fmt(r['top10_spread_pct'], 3)}</td></tr>")
        h.append("</table>")

    # parameters and provenance
    h.append("<h2>Interpretations and fitted values</h2><table><tr><th>item</th><th>kind</th><th>evidence</th></tr>")
    for item, kind, why in INTERPRETATIONS:
        h.append(f"<tr><td class='txt'>{html.escape(item)}</td><td class='txt'>{kind}</td><td class='txt'>{html.escape(why)}</td></tr>")
    h.append("</table><h2>Parameters used</h2><table><tr><th>key</th><th>value</th></tr>")
    for k, v in _flatten(params.model_dump(mode="json")):
        h.append(f"<tr><td class='txt'><code>{html.escape(k)}</code></td><td class='txt'>{html.escape(str(v))}</td></tr>")
    h.append("</table><h2>Software and run time</h2><table><tr><th>item</th><th>value</th></tr>")
    for k, v in meta["versions"].items():
        h.append(f"<tr><td class='txt'>{html.escape(k)}</td><td class='txt'>{html.escape(str(v))}</td></tr>")
    for k, v in meta["timings_s"].items():
        h.append(f"<tr><td class='txt'>time: {html.escape(k)}</td><td>{v:.2f} s</td></tr>")
    h.append("</table><p>Files: " + ", ".join(f'<a href="{p.relative_to(out)}">{p.relative_to(out)}</a>'
                                               for p in sorted(out.rglob("*")) if p.is_file() and p.name != "report.html")
             + "</p></body></html>")
    path = out / "report.html"
    tmp = path.with_suffix(".html.tmp")
    tmp.write_text("\n".join(h))
    tmp.replace(path)
    return path
