"""Property-based fuzz of the command line: every command, every option, every parameter key.

Each example gives one command one bad value (a malformed vector, a wrong type, NaN, inf, a negative or
a huge number, a bad path) and asserts what the README promises for bad input: exit status 2, exactly one
line on stderr naming the option or the key (and the file), no traceback, and no output left behind.
The heavy kernels are replaced by a tripwire, so input that is not refused before work fails at once.

Examples per property: a small number by default (the whole suite stays fast); set CI=true for more.
"""

import itertools
import os
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel
from typer.testing import CliRunner

from aircdpr.cli import MAX_GENERATIONS, MAX_POINTS, MAX_RUNS, app
from aircdpr.params import Params, available_presets, read_toml

settings.register_profile("small", max_examples=40, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
settings.register_profile("ci", parent=settings.get_profile("small"), max_examples=600)
PROFILE = settings.get_profile("ci" if os.environ.get("CI", "").lower() == "true" else "small")

RUNNER = CliRunner()
_COUNTER = itertools.count()


class WorkStarted(Exception):
    """Raised by the tripwires: the command began real work on input it should have refused."""


@pytest.fixture
def tripwire(monkeypatch):
    import aircdpr.cable as cable
    import aircdpr.cable_study as cable_study
    import aircdpr.design as design
    import aircdpr.mission as mission
    import aircdpr.optimizers as optimizers
    import aircdpr.paper as paper
    import aircdpr.sweep as sweep
    import aircdpr.workspace as workspace

    def stop(*a, **k):
        raise WorkStarted("work started on bad input")
    for mod, name in [(cable, "cable_profile"), (cable_study, "cable_profile"), (cable, "solve_cable"), (workspace, "evaluate_points"),
                      (workspace, "workspace_map"), (design, "design_database"), (optimizers, "optimize"),
                      (mission, "monte_carlo"), (paper, "reproduce_cable"), (paper, "run_report"),
                      (sweep, "run_sweep")]:
        monkeypatch.setattr(mod, name, stop)


def invoke(args, needles, out: Path | None = None):
    """Run the CLI in-process and check the bad-input contract."""
    r = RUNNER.invoke(app, [str(a) for a in args])
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    context = f"aircdpr {' '.join(map(str, args))!r}: exit {r.exit_code}, stderr {r.stderr!r}"
    assert r.exit_code == 2, context
    assert len(lines) == 1, context
    assert "Traceback" not in r.stderr and "np.float64" not in r.stderr, context
    assert any(n in lines[0] for n in needles), f"{context}: names none of {needles}"
    assert r.stdout == "", context
    if out is not None:
        assert not out.exists(), f"{context}: left {out} behind"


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

# command -> (arguments that make the rest valid, {option: strategy of bad values})
COMMANDS = {
    "cable profile": (["--points", "3"], {
        "--L0": bad_float(True), "--tB": st.one_of(bad_vector(), st.just("0,0,0")), "--wind": bad_vector(),
        "--points": bad_int(2, MAX_POINTS), "--model": bad_word({"closed", "exact"})}),
    "cable solve": (["--end", "1,2,3", "--L0", "3.8"], {
        "--anchor": bad_vector(), "--end": st.one_of(bad_vector(), st.just("0,0,0")), "--L0": bad_float(True),
        "--wind": bad_vector()}),
    "map": (["--ctll", "500"], {"--ctll": bad_float(False), "--point": st.one_of(bad_vector(), OUTSIDE)}),
    "optimize": (["--no-sensitivity"], {
        "--method": bad_word({"exhaustive", "ga", "nsga2"}), "--seed": bad_int(*SEED32),
        "--ctll-step": bad_ctll_step(), "--generations": bad_int(1, MAX_GENERATIONS)}),
    "report": (["--no-sensitivity"], {"--ctll-step": bad_ctll_step(), "--seed": bad_int(*SEED32)}),
    "mission": (["--runs", "5", "--gust-study", "--sweep-runs", "5"], {
        "--runs": bad_int(1, MAX_RUNS), "--sweep-runs": bad_int(1, MAX_RUNS), "--seed": bad_int(*SEED63),
        "--design": st.one_of(bad_vector().filter(lambda s: s not in ("initial", "optimal")), OUTSIDE),
        "--ctll": bad_float(False), "--gust-rms": bad_float(False)}),
    "reproduce cable": ([], {}),
    "sweep": (["SWEEPFILE"], {"--workers": bad_int(1, 4 * (os.cpu_count() or 1))}),
}
WITH_OUT = {"map", "optimize", "report", "mission", "reproduce cable", "sweep"}
WITH_PARAMS = [c for c in COMMANDS if c != "sweep"]
GOOD_SWEEP = 'preset = "paper"\n[vary]\n"robot.pb_m" = [0.8]\n[compute]\nctll_step_N = 500.0\n'


def _fresh(tmp: Path) -> Path:
    return tmp / f"out-{next(_COUNTER)}"


def _base(command, tmp: Path):
    args = command.split() + COMMANDS[command][0]
    if "SWEEPFILE" in args:
        f = tmp / "good-sweep.toml"
        f.write_text(GOOD_SWEEP)
        args[args.index("SWEEPFILE")] = str(f)
    out = _fresh(tmp) if command in WITH_OUT else None
    if out is not None:
        args += ["--out", out]
    return args, out


OPTION_CASES = [(c, o) for c, (_, opts) in COMMANDS.items() for o in opts]


@PROFILE
@given(data=st.data())
def test_every_option_refuses_bad_values(data, tripwire, tmp_path_factory):
    tmp = tmp_path_factory.getbasetemp() / "fuzz-options"
    tmp.mkdir(exist_ok=True)
    command, option = data.draw(st.sampled_from(OPTION_CASES), label="command, option")
    value = data.draw(COMMANDS[command][1][option], label=option)
    args, out = _base(command, tmp)
    invoke(args + [f"{option}={value}"], [option], out)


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
        r = RUNNER.invoke(app, [str(a) for a in args + ["--config", cfg]])
        assert cfg.name in r.stderr, f"{r.stderr!r} does not name the file"
    else:
        invoke(args + ["--preset", _preset_for(key), "--set", f"{key}={value}"], [key], out)
