"""Property-based fuzz of the command line: every command, every option, every parameter key.

Each example gives one command one bad value (a malformed vector, a wrong type, NaN, inf, a negative or
a huge number, a bad path) and asserts what the README promises for bad input: exit status 2, exactly one
line on stderr naming the option or the key (and the file), no traceback, and no output left behind.
The heavy kernels (and the capture's MoorDyn run, ``dynamics.simulate``) are replaced by a tripwire, so
input that is not refused before work fails at once. Every key of ``[capture]``, ``[uav]`` and a sweep's
``[capture]`` table, read from their pydantic models, is given huge, tiny, NaN and infinite values through
``--set``, a config file and a sweep file (:func:`test_every_capture_and_uav_key_refuses_extreme_values`).

Examples per property: a small number by default (the whole suite stays fast); set CI=true for more.
The commands run in-process on the click command built once (building it takes ~0.5 s per call).
"""

import itertools
import os
import time
import typing
from pathlib import Path

import pytest
import typer.main
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from aircdpr.app.cli import app
from aircdpr.app.cli.cable import MAX_POINTS
from aircdpr.app.cli.mission import MAX_RUNS
from aircdpr.app.cli.optimize import MAX_GENERATIONS
from aircdpr.analyses.dynamics import SCENARIOS
from aircdpr.ground.params import (MAX_CAPTURE_SEGMENTS, CaptureParams, Params, UavParams, available_presets, load_params,
                            read_toml)
from aircdpr.analyses.sweep import CaptureTable

settings.register_profile("small", max_examples=100, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
settings.register_profile("ci", parent=settings.get_profile("small"), max_examples=600)
PROFILE = settings.get_profile("ci" if os.environ.get("CI", "").lower() == "true" else "small")

RUNNER = CliRunner()
COMMAND = typer.main.get_command(app)
_COUNTER = itertools.count()
PAPER = load_params("paper")
STRENGTH = PAPER.cable.breaking_strength_N


class WorkStarted(Exception):
    """Raised by the tripwires: the command began real work on input it should have refused."""


@pytest.fixture
def tripwire(monkeypatch):
    import aircdpr.kernels.cable as cable
    import aircdpr.analyses.cable_study as cable_study
    import aircdpr.analyses.design as design
    import aircdpr.analyses.dynamics.scenarios as dynamics  # the run_capture's MoorDyn run: the simulate it calls
    import aircdpr.analyses.mission as mission
    import aircdpr.analyses.optimizers as optimizers
    import aircdpr.app.paper as paper
    import aircdpr.analyses.sweep as sweep
    import aircdpr.analyses.workspace as workspace

    def stop(*a, **k):
        raise WorkStarted("work started on bad input")
    for mod, name in [(cable, "cable_profile"), (cable_study, "cable_profile"), (cable, "solve_cable"), (workspace, "evaluate_points"),
                      (workspace, "workspace_map"), (design, "design_database"), (optimizers, "optimize"),
                      (mission, "monte_carlo"), (paper, "reproduce_cable"), (paper, "run_report"),
                      (sweep, "run_sweep"), (dynamics, "simulate")]:
        monkeypatch.setattr(mod, name, stop)


def invoke(args, needles, out: Path | None = None, seconds: float | None = None):
    """Run the CLI in-process and check the bad-input contract (refused within ``seconds`` if given)."""
    t0 = time.perf_counter()
    r = RUNNER.invoke(COMMAND, [str(a) for a in args])
    took = time.perf_counter() - t0
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    context = f"aircdpr {' '.join(map(str, args))!r}: exit {r.exit_code}, stderr {r.stderr!r}"
    assert r.exit_code == 2, context
    assert len(lines) == 1, context
    assert "Traceback" not in r.stderr and "np.float64" not in r.stderr, context
    assert any(n in lines[0] for n in needles), f"{context}: names none of {needles}"
    assert r.stdout == "", context
    if out is not None:
        assert not out.exists(), f"{context}: left {out} behind"
    if seconds is not None:
        assert took <= seconds, f"{context}: refused after {took:.2f} s"
    return lines[0]


# ---------------------------------------------------------------- bad values, by kind

FIN = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
NON_FINITE = st.sampled_from(["nan", "inf", "-inf", "NaN", "1e400", "-1e999"])
WORD = st.text(alphabet="abcxyz_-+!,;:/ ", min_size=1, max_size=8).filter(lambda s: not _is_float(s))
NEGATIVE = st.floats(max_value=-1e-300, min_value=-1e308, allow_nan=False).map(repr)


def _is_float(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def _is_int(s):
    try:
        int(s)
        return True
    except ValueError:
        return False


def bad_vector():
    wrong_count = st.lists(FIN, max_size=6).filter(lambda v: len(v) != 3).map(lambda v: ",".join(map(repr, v)))
    bad_entry = st.tuples(st.lists(FIN, min_size=3, max_size=3), st.integers(0, 2),
                          st.one_of(NON_FINITE, WORD, st.sampled_from(["", "true", "1,2"]))).map(
        lambda t: ",".join(t[2] if i == t[1] else repr(x) for i, x in enumerate(t[0])))
    return st.one_of(wrong_count, bad_entry, WORD)


def bad_gust():
    """--gust AMPLITUDE,LENGTH spelled wrong: not two entries, or an entry not a finite number."""
    wrong_count = st.lists(FIN, max_size=5).filter(lambda v: len(v) != 2).map(lambda v: ",".join(map(repr, v)))
    bad_entry = st.tuples(st.integers(0, 1), st.one_of(NON_FINITE, WORD, st.sampled_from(["", "true"]))).map(
        lambda t: ",".join(t[1] if i == t[0] else "20.0" for i in range(2)))
    return st.one_of(wrong_count, bad_entry, WORD)


def bad_float(positive: bool):
    zero = [st.sampled_from(["0", "0.0", "-0.0"])] if positive else []
    return st.one_of(NON_FINITE, NEGATIVE, WORD, st.just(""), *zero)


def bad_int(lo: int, hi: int):
    below = st.integers(min_value=-10**30, max_value=lo - 1).map(str)
    above = st.integers(min_value=hi + 1, max_value=10**30).map(str)
    not_int = st.one_of(st.sampled_from(["1.5", "1e3", "", "true", "0x10", "nan"]), WORD).filter(lambda s: not _is_int(s))
    return st.one_of(below, above, not_int)


def bad_ctll_step():
    # refused: not > 0, more than 301 levels (step < 5 N), or not dividing the top level 1500 N
    non_divisor = st.floats(5.0, 1.0e300).filter(lambda s: abs(round(1500.0 / s) * s - 1500.0) > 1e-6)
    return st.one_of(bad_float(True), st.floats(1e-300, 4.99).map(repr), non_divisor.map(repr))


def bad_word(valid):
    return WORD.filter(lambda s: s not in valid)


OUTSIDE = st.sampled_from(["100,0,0", "0,0,0", "0,0,-5", "0,30,3", "30,0,3"])  # not in the workspace

SEED32, SEED63 = (0, 2**32 - 1), (0, 2**63 - 1)
HUGE = st.floats(1e4, 1e308)  # finite, and far beyond any bound of a speed, a mass or a load here


def huge_vector(axis: int = 0):
    """A finite vector with one huge component (an airflow, a load, an impulse)."""
    return HUGE.map(lambda v: ",".join(repr(v) if i == axis else "0.0" for i in range(3)))


def with_args(*cases):
    """A flag's bad uses: (extra arguments, the names one of which the refusal must name)."""
    return st.sampled_from(cases)


# label -> (argv that makes the rest valid, {option: strategy of bad values (a value for --option=, or a
# tuple (arguments, names) for a flag)})
MOVE = ["capture", "--scenario", "move", "--to", "4.6,0,3.2", "--speed", "0.1"]
COMMANDS = {
    "cable profile": (["cable", "profile", "--points", "3"], {
        "--L0": bad_float(True), "--tB": st.one_of(bad_vector(), st.just("0,0,0")),
        "--wind": st.one_of(bad_vector(), huge_vector()),
        "--points": bad_int(2, MAX_POINTS), "--model": bad_word({"closed", "exact"})}),
    "cable solve": (["cable", "solve", "--end", "1,2,3", "--L0", "3.8"], {
        "--anchor": bad_vector(), "--end": st.one_of(bad_vector(), st.just("0,0,0")), "--L0": bad_float(True),
        "--wind": st.one_of(bad_vector(), huge_vector(), huge_vector(2)), "--model": bad_word({"closed", "exact"})}),
    "map": (["map", "--ctll", "500"], {
        "--ctll": bad_float(False), "--point": st.one_of(bad_vector(), OUTSIDE),
        "--load": st.one_of(bad_vector(), st.floats(4.01 * STRENGTH, 1e308).map(lambda v: f"0,0,{v!r}")),
        "--cable-model": bad_word({"closed", "exact"}),
        "--uav": with_args((["--uav", "--load", "1,2,3"], ["--uav"]),
                           (["--uav", "--set", "uav.mass_kg=1e308"], ["uav.mass_kg"]),
                           (["--uav", "--set", "uav.drag_area_m2=1e9"], ["uav.drag_area_m2"]))}),
    "optimize": (["optimize", "--no-sensitivity"], {
        "--method": bad_word({"exhaustive", "ga", "nsga2"}), "--seed": bad_int(*SEED32),
        "--ctll-step": bad_ctll_step(), "--generations": bad_int(1, MAX_GENERATIONS),
        "--cable-model": bad_word({"closed", "exact"}),
        "--require-capacity": with_args((["--require-capacity", "--set", "uav.mass_kg=1e308"], ["uav.mass_kg"]),
                                        (["--require-capacity", "--set", "uav.lift_fraction=2"], ["uav.lift_fraction"]),
                                        (["--require-capacity", "--set", "uav.drag_area_m2=1e9"], ["uav.drag_area_m2"]))}),
    "report": (["report", "--no-sensitivity"], {"--ctll-step": bad_ctll_step(), "--seed": bad_int(*SEED32),
                                                "--cable-model": bad_word({"closed", "exact"})}),
    "mission": (["mission", "--runs", "5", "--gust-study", "--sweep-runs", "5"], {
        "--runs": bad_int(1, MAX_RUNS), "--sweep-runs": bad_int(1, MAX_RUNS), "--seed": bad_int(*SEED63),
        "--design": st.one_of(bad_vector().filter(lambda s: s not in ("initial", "optimal")), OUTSIDE),
        "--ctll": bad_float(False), "--gust-rms": bad_float(False)}),
    "reproduce cable": (["reproduce", "cable"], {}),
    "sweep": (["sweep", "SWEEPFILE"], {"--workers": bad_int(1, 4 * (os.cpu_count() or 1)),
                                       "--scheduler": st.sampled_from(["tcp://", "tcp://head", "head:0", "head:65536",
                                                                       "http://head:8786", "tcp://head:port", ":8786"])}),
    # the capture: its options, each with the scenario it belongs to
    "capture": (["capture"], {
        "--scenario": bad_word(set(SCENARIOS)), "--point": st.one_of(bad_vector(), OUTSIDE),
        "--ctll": st.one_of(bad_float(False), st.floats(STRENGTH, 1e308).map(repr)),  # no cable can carry it
        "--design": bad_word({"initial", "optimal"}),
        "--duration": st.one_of(bad_float(True), st.floats(600.001, 1e308).map(repr),
                                st.floats(1e-9, 0.2).map(repr)),  # ends before the hook crosses the rope at 0.2 s
        "--segments": bad_int(2, MAX_CAPTURE_SEGMENTS),
        "--engine": bad_word({"moordyn", "quasi-static"}),
        # more than 4 x the breaking strength in weight (5260 kg); a smaller mass the point cannot hold takes
        # the exact statics (~1 s): tests/test_params.py
        "--uav-mass": st.one_of(bad_float(True), st.floats(5300.0, 1e308).map(repr)),
        "--closing-speed": st.one_of(bad_float(True), st.floats(100.0, 1e308).map(repr)),
        "--compensated": with_args((["--compensated", "--set", "capture.segments=300"], ["capture.segments"])),
        # the carrier (carrier.*): n in (0, 3.8]; a gust U,H with |U| <= 30 m/s, H 9.144-106.68 m; sigma 0-20 m/s
        "--load-factor": st.one_of(bad_float(True), st.floats(3.8001, 1e308).map(repr)),
        "--gust": st.one_of(bad_gust(), st.floats(30.001, 1e308).map(lambda u: f"{u!r},30"),
                            st.floats(106.69, 1e308).map(lambda h: f"5,{h!r}"), st.floats(0.0, 9.14).map(lambda h: f"5,{h!r}")),
        "--turbulence": st.one_of(NON_FINITE, NEGATIVE, WORD, st.just(""), st.floats(20.001, 1e308).map(repr)),
        "--turbulence-seed": bad_int(*SEED63)}),
    "capture impulse": (["capture", "--scenario", "impulse", "--impulse", "0,1,0"], {  # the last --impulse counts
        "--impulse": st.one_of(bad_vector(), huge_vector(1))}),  # 1e4 N s normal to the rod: tests/test_params.py
    "capture move": (MOVE, {
        "--to": st.one_of(bad_vector(), OUTSIDE), "--speed": bad_float(True),
        "--feedback-gain": st.one_of(bad_float(False), st.floats(10.001, 1e308).map(repr))}),
    "capture track": (["capture", "--scenario", "track"], {
        "--seed": bad_int(*SEED63), "--feedback-gain": st.one_of(bad_float(False), st.floats(10.001, 1e308).map(repr))}),
}
WITH_OUT = {"map", "optimize", "report", "mission", "reproduce cable", "sweep", "capture", "capture impulse",
            "capture move", "capture track"}
WITH_PARAMS = [c for c in COMMANDS if c != "sweep" and not c.startswith("capture ")]
GOOD_SWEEP = 'preset = "paper"\n[vary]\n"robot.pb_m" = [0.8]\n[compute]\nctll_step_N = 500.0\n'


def _fresh(tmp: Path) -> Path:
    return tmp / f"out-{next(_COUNTER)}"


def _base(command, tmp: Path):
    args = list(COMMANDS[command][0])
    if "SWEEPFILE" in args:
        f = tmp / "good-sweep.toml"
        f.write_text(GOOD_SWEEP)
        args[args.index("SWEEPFILE")] = str(f)
    out = _fresh(tmp) if command in WITH_OUT else None
    if out is not None:
        args += ["--out", out]
    return args, out


OPTION_CASES = [(c, o) for c, (_, opts) in COMMANDS.items() for o in opts]
PATH_OPTIONS = {"--out", "--cache-dir", "--config", "--preset", "--set"}  # test_bad_paths_are_refused


def test_the_fuzz_covers_every_option_that_takes_a_value():
    """Every option of every command (from the app itself) that takes a value is fuzzed here or by the paths
    test; a flag is on or off, fuzzed where a combination is bad input (--uav, --require-capacity)."""
    from aircdpr.app.cli import leaf_commands
    fuzzed: dict[str, set] = {}
    for argv, opts in COMMANDS.values():
        fuzzed.setdefault(" ".join(a for a in argv[:2] if not a.startswith("-") and a != "SWEEPFILE"), set()).update(opts)
    for name, command in leaf_commands():
        values = {p.opts[0] for p in command.params if p.opts[0].startswith("--") and not getattr(p, "is_flag", False)}
        assert values - fuzzed.get(name, set()) - PATH_OPTIONS == set(), name


@PROFILE
@given(data=st.data())
def test_every_option_refuses_bad_values(data, tripwire, tmp_path_factory):
    tmp = tmp_path_factory.getbasetemp() / "fuzz-options"
    tmp.mkdir(exist_ok=True)
    command, option = data.draw(st.sampled_from(OPTION_CASES), label="command, option")
    value = data.draw(COMMANDS[command][1][option], label=option)
    args, out = _base(command, tmp)
    extra, needles = value if isinstance(value, tuple) else ([f"{option}={value}"], [option])
    invoke(args + extra, needles, out)


# ---------------------------------------------------------------- paths

@PROFILE
@given(data=st.data())
def test_bad_paths_are_refused(data, tripwire, tmp_path_factory):
    tmp = tmp_path_factory.getbasetemp() / "fuzz-paths"
    tmp.mkdir(exist_ok=True)
    a_file = tmp / "a-file.txt"
    a_file.write_text("not a folder")
    bad_toml = tmp / "bad.toml"
    bad_toml.write_text("[robot\n")
    latin1 = tmp / "latin1.toml"
    latin1.write_bytes(b'preset = "paper"\nname = "caf\xe9"\n')
    unknown = tmp / "unknown-key.toml"
    unknown.write_text('preset = "paper"\n[robot]\npb_mm = 0.8\n')
    kind = data.draw(st.sampled_from(["out", "cache", "config", "preset", "set", "init", "sweep-file"]))
    if kind in ("out", "cache"):
        command = data.draw(st.sampled_from(sorted(WITH_OUT) if kind == "out" else ["optimize", "report"]))
        opt = "--out" if kind == "out" else "--cache-dir"
        target = data.draw(st.sampled_from([a_file, a_file / "inside", a_file / "a" / "b"]))
        args, out = _base(command, tmp)
        invoke(args + [f"{opt}={target}"], [opt], out)
    elif kind == "config":
        command = data.draw(st.sampled_from(WITH_PARAMS))
        path, needles = data.draw(st.sampled_from([
            (tmp, ["--config"]), (tmp / "missing.toml", ["missing.toml"]), (bad_toml, ["bad.toml"]),
            (latin1, ["latin1.toml"]), (unknown, ["robot.pb_mm"])]))
        if command == "reproduce cable" and path == unknown:
            needles = ["robot.pb_mm", "cable_test"]  # refused for the key or the missing section
        args, out = _base(command, tmp)
        invoke(args + ["--config", path], needles, out)
    elif kind == "preset":
        command = data.draw(st.sampled_from(WITH_PARAMS))
        name = data.draw(WORD.filter(lambda s: s not in available_presets()))
        args, out = _base(command, tmp)
        invoke(args + [f"--preset={name}"], ["preset"], out)
    elif kind == "set":
        command = data.draw(st.sampled_from(WITH_PARAMS))
        text = data.draw(st.one_of(st.sampled_from(["=1", "robot", "robot.=1", ".pb_m=1", "nosuch.key=1",
                                                    "robot.pb_mm=0.8", "robot.pb_m.x=1"]),
                                   WORD.filter(lambda s: "=" not in s)))
        args, out = _base(command, tmp)
        invoke(args + [f"--set={text}"], ["--set", text.split("=")[0] or "--set"], out)
    elif kind == "init":
        target = data.draw(st.sampled_from([tmp, a_file / "c.toml", a_file]))
        force = data.draw(st.booleans()) if target != a_file else False
        before = sorted(p.name for p in tmp.iterdir())
        invoke(["init", target] + (["--force"] if force else []), ["FILE", str(target)])
        assert sorted(p.name for p in tmp.iterdir()) == before
    else:
        target, needles = data.draw(st.sampled_from([(tmp, ["FILE"]), (tmp / "missing.toml", ["missing.toml"]),
                                                     (bad_toml, ["bad.toml"])]))
        out = _fresh(tmp)
        invoke(["sweep", target, "--out", out], needles, out)


# ---------------------------------------------------------------- every parameter key

def _leaves(model: type[BaseModel], prefix: str = ""):
    """(dotted key, field) for every leaf of the parameter schema."""
    for name, field in model.model_fields.items():
        args = typing.get_args(field.annotation) or (field.annotation,)
        sub = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        if sub:
            yield from _leaves(sub[0], f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", field


LEAVES = [(k, f) for k, f in _leaves(Params) if k != "name"]  # any string is a valid name
PRESET_SECTIONS = {p: set(read_toml(Path(__file__).parents[1] / "src/aircdpr/presets" / f"{p}.toml"))
                   for p in available_presets()}


def _lower_bound(field):
    for m in field.metadata:
        for attr in ("gt", "ge"):
            if getattr(m, attr, None) is not None:
                return attr, getattr(m, attr)
    return None


def bad_param_values(field):
    """TOML literals that are wrong for this field whatever the design."""
    ann = field.annotation
    origin, args = typing.get_origin(ann), typing.get_args(ann)
    common = [st.sampled_from(["nan", "inf", "-inf", "true", "false", '"abc"', "{a = 1}", "1979-05-27"])]
    if origin is tuple:  # a vector or a list
        n = None if (len(args) == 2 and args[1] is Ellipsis) else len(args)
        entries = st.sampled_from(["nan", "inf", "true", '"a"', "[1.0]"])
        shapes = [st.just("1.0"), st.just("-1.0"), entries.map(lambda e: f"[{e}]")]
        if n is not None:
            shapes.append(st.integers(0, 6).filter(lambda k: k != n).map(lambda k: "[" + ", ".join(["1.0"] * k) + "]"))
            shapes.append(st.tuples(st.integers(0, n - 1), entries).map(
                lambda t: "[" + ", ".join(t[1] if i == t[0] else "1.0" for i in range(n)) + "]"))
        else:
            shapes.append(st.just("[]"))
        return st.one_of(*common, *shapes)
    if origin is dict:
        return st.one_of(*common, st.sampled_from(["1.0", "[1.0, 2.0, 3.0]", "{}", "{C1 = [1.0, 2.0]}",
                                                   "{C1 = [nan, 0.0, 3.0]}", '{C1 = "x"}']))
    if origin is typing.Literal:
        return st.one_of(*common, st.just('"not-an-option"'), st.just("1.0"))
    wrong = [st.sampled_from(["[1.0, 2.0]", "[]"])]
    if ann is int:
        wrong.append(st.sampled_from(["1.5", "-0.5"]))
    bound = _lower_bound(field)
    if bound is not None:
        kind, lo = bound
        wrong.append(NEGATIVE if lo == 0 else st.floats(-1e308, lo, exclude_max=kind == "ge").map(repr))
        if kind == "gt":
            wrong.append(st.just(repr(float(lo))))
    return st.one_of(*common, *wrong)


def _toml(key: str, value: str) -> str:
    if "." in key:
        section, name = key.split(".", 1)
        return f'preset = "{_preset_for(key)}"\n[{section}]\n{name} = {value}\n'
    return f'preset = "{_preset_for(key)}"\n{key} = {value}\n'


def _preset_for(key: str) -> str:
    section = key.split(".")[0]
    return next(p for p in ("paper", "paper-cable-test") if section in PRESET_SECTIONS[p])


def _commands_for(key: str) -> list[str]:
    preset = _preset_for(key)
    if preset == "paper":
        return [c for c in WITH_PARAMS if c != "reproduce cable"]
    return ["cable profile", "cable solve", "reproduce cable"]


@PROFILE
@given(data=st.data())
def test_every_parameter_key_refuses_bad_values(data, tripwire, tmp_path_factory):
    tmp = tmp_path_factory.getbasetemp() / "fuzz-params"
    tmp.mkdir(exist_ok=True)
    key, field = data.draw(st.sampled_from(LEAVES), label="key")
    value = data.draw(bad_param_values(field), label="value")
    command = data.draw(st.sampled_from(_commands_for(key)), label="command")
    args, out = _base(command, tmp)
    if data.draw(st.booleans(), label="through a config file"):
        cfg = tmp / f"cfg-{next(_COUNTER)}.toml"
        cfg.write_text(_toml(key, value))
        invoke(args + ["--config", cfg], [key], out)
        r = RUNNER.invoke(COMMAND, [str(a) for a in args + ["--config", cfg]])
        assert cfg.name in r.stderr, f"{r.stderr!r} does not name the file"
    else:
        invoke(args + ["--preset", _preset_for(key), "--set", f"{key}={value}"], [key], out)


# ---------------------------------------------------------------- every key of [capture], [uav], a sweep's [capture]

def _bounds(field):
    """(kind, value) of the field's lower and upper bounds, from its pydantic metadata (None: unbounded)."""
    lo = hi = None
    for m in field.metadata:
        lo = next(((a, getattr(m, a)) for a in ("gt", "ge") if getattr(m, a, None) is not None), lo)
        hi = next(((a, getattr(m, a)) for a in ("lt", "le") if getattr(m, a, None) is not None), hi)
    return lo, hi


def extreme_values(field) -> dict[str, str]:
    """TOML literals a key must refuse: huge (far beyond any of its bounds: the field's own, the UAV's load,
    the rope's peak, the capture's work), tiny (the smallest step below its lower bound), NaN and +-inf."""
    lo, _ = _bounds(field)
    whole = field.annotation is int
    out = {"huge": "1" + "0" * 30 if whole else "1e300", "nan": "nan", "inf": "inf", "-inf": "-inf"}
    if lo is not None:
        kind, bound = lo
        out["tiny"] = (str(bound - 1) if whole else repr(float(bound)) if kind == "gt"
                       else repr(float(bound) - 5e-324) if bound else "-5e-324")
    return out


PARAM_KEYS = [(f"{section}.{name}", field) for section, model in (("capture", CaptureParams), ("uav", UavParams))
              for name, field in model.model_fields.items()]
TABLE_KEYS = list(CaptureTable.model_fields)  # a sweep's [capture] table
SWEEP_WITH_CAPTURE = GOOD_SWEEP + "[capture]\nduration_s = 0.5\n"
REFUSED_WITHIN_S = 2.0  # the Acceptance of issue 19: no more than 2 s before the refusal (measured: under 0.1 s)


def test_the_capture_and_uav_keys_have_ranges():
    """A new key of [capture] or [uav] states its lower bound (a tiny value is then refused by its own rule)."""
    assert {"capture.segments", "capture.coupling_dt_s", "capture.settle_s", "uav.mass_kg"} <= {k for k, _ in PARAM_KEYS}
    assert TABLE_KEYS == ["duration_s", "segments", "settle_s", "engine", "at"]
    for key, field in PARAM_KEYS:
        if typing.get_origin(field.annotation) is typing.Literal:  # a choice (uav.model): no range, its values
            continue
        assert _bounds(field)[0] is not None, f"{key}: no lower bound"


def _channels(key: str, value: str, tmp: Path, which: range):
    """(arguments, names the refusal must contain) of one bad value through --set (0), a config file (1) and a
    sweep file (2), those in ``which``."""
    section, name = key.split(".")
    command = "report" if next(_COUNTER) % 2 else "capture"  # both commands that run the capture
    for channel in which:
        if channel == 0:
            yield [command, "--set", f"{key}={value}"], [key]
        elif channel == 1:
            cfg = tmp / f"cfg-{next(_COUNTER)}.toml"
            cfg.write_text(f'preset = "paper"\n[{section}]\n{name} = {value}\n')
            yield [command, "--config", cfg], [key, cfg.name]
        else:
            sweep = tmp / f"sweep-{next(_COUNTER)}.toml"
            sweep.write_text(GOOD_SWEEP + f'[fixed]\n"{key}" = {value}\n[capture]\nduration_s = 0.5\n')
            yield ["sweep", sweep], [key, sweep.name]


FULL = PROFILE is settings.get_profile("ci")  # CI=true: every value through every channel


def test_every_capture_and_uav_key_refuses_extreme_values(tripwire, tmp_path):
    """Every key of [capture] and [uav] (from the pydantic models) with huge, tiny, NaN and infinite values,
    through --set, a config file and a sweep file, and every key of a sweep's [capture] table: exit 2, one line
    naming the key (and the file), nothing left behind, refused within 2 s. By default each value goes through
    one channel in turn (each key still through all three, over its 4-5 values); with CI=true through all."""
    cases = 0
    for i, (key, field) in enumerate(PARAM_KEYS):
        for j, (kind, value) in enumerate(extreme_values(field).items()):
            which = range(3) if FULL else range((i + j) % 3, (i + j) % 3 + 1)
            for args, needles in _channels(key, value, tmp_path, which):
                out = _fresh(tmp_path)
                line = invoke(args + ["--out", out], [key], out, REFUSED_WITHIN_S)
                assert all(n in line for n in needles), f"{kind} {key}={value}: {line!r} does not name {needles}"
                cases += 1
    for name, field in CaptureTable.model_fields.items():
        values = {"huge": "1" + "0" * 30, "tiny": "-5e-324", "nan": "nan", "inf": "inf", "-inf": "-inf"}
        for kind, value in values.items():
            f = tmp_path / f"table-{next(_COUNTER)}.toml"
            f.write_text(SWEEP_WITH_CAPTURE.replace("duration_s = 0.5", f"{name} = {value}"))
            out = _fresh(tmp_path)
            line = invoke(["sweep", f, "--out", out], [f"capture.{name}"], out, REFUSED_WITHIN_S)
            assert f.name in line, f"{kind} capture.{name}={value}: {line!r} does not name the file"
            cases += 1
    assert cases == (3 if FULL else 1) * sum(len(extreme_values(f)) for _, f in PARAM_KEYS) + 5 * len(TABLE_KEYS)
