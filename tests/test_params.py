import math
import time
import tomllib
from importlib import resources

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from aircdpr.params import (MAX_ARRAY_BYTES, ParameterError, StrictBool, StrictFloat, StrictInt, available_presets,
                            load_params, validate_value, workload)
from aircdpr.workspace import interception_centers, interception_space, workspace_grid


def _preset_tree(name):
    return tomllib.loads((resources.files("aircdpr") / "presets" / f"{name}.toml").read_text())


def _leaves(tree, prefix=""):
    """(dotted key, value) of every parameter of a preset (table-valued parameters opened up)."""
    for k, v in tree.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from _leaves(v, key)
        else:
            yield key, v


def _refused(overrides=None, preset="paper", config=None):
    with pytest.raises(ParameterError) as exc:
        load_params(preset, config, overrides)
    return str(exc.value)


def test_presets_ship_and_load():
    assert {"paper", "paper-cable-test"} <= set(available_presets())
    p = load_params("paper")
    assert p.cable.youngs_modulus_Pa == 1.6e9 and p.robot.pb_m == 0.8
    assert p.cable.EA == pytest.approx(1.6e9 * 7.854e-5)
    c = load_params("paper-cable-test")
    assert c.cable.density_kg_m3 == 5160 and c.gravity_mps2 == (0.0, 0.0, -9.8)


def test_user_file_overrides_preset(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('preset = "paper"\n[robot]\npb_m = 0.9\n')
    p = load_params(config=f)
    assert p.robot.pb_m == 0.9 and p.robot.span_x_m == 4.0
    q = load_params("paper", overrides=["robot.pb_m=0.85", "air.velocity_mps=[-60, 0, 0]"])
    assert q.robot.pb_m == 0.85 and q.air.velocity_mps == (-60.0, 0.0, 0.0)


@pytest.mark.parametrize("text, key", [
    ('[robot]\npb_mm = 0.9\n', "robot.pb_mm"),
    ('[cable]\ndiameter_m = -0.01\n', "cable.diameter_m"),
    ('[cable]\nyoungs_modulus_Pa = 0\n', "cable.youngs_modulus_Pa"),
    ('[air]\ndensity_kg_m3 = nan\n', "air.density_kg_m3"),
    ('[air]\nvelocity_mps = [1, 2]\n', "air.velocity_mps"),
    ('[robot]\nrod_length_max_m = 1.0\n', "robot.rod_length_max_m"),
])
def test_bad_values_are_refused_naming_key_and_file(tmp_path, text, key):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    msg = _refused(config=f)
    assert msg.startswith(f"{f}: {key}: ")


def test_malformed_file_and_unknown_preset(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[cable\ndiameter_m = 1\n")
    with pytest.raises(ParameterError, match="broken.toml: malformed TOML"):
        load_params(config=f)
    with pytest.raises(ParameterError, match="unknown preset 'nope'"):
        load_params("nope")
    with pytest.raises(ParameterError, match="file not found"):
        load_params(config=tmp_path / "missing.toml")
    assert _refused(["nosection.x=1"]).startswith("--set: nosection.x: unknown key")


def test_params_are_frozen(paper):
    with pytest.raises(ValidationError, match="frozen"):
        paper.robot.pb_m = 1.0  # type: ignore[misc]
    assert paper.robot.pb_m == 0.8
    assert math.isclose(paper.replace(**{"robot.pb_m": 0.7}).robot.pb_m, 0.7)


# ---------------------------------------------------------------- item 2: a number where a list is expected

def _vector_keys():
    for preset in available_presets():
        for key, value in _leaves(_preset_tree(preset)):
            if isinstance(value, list):
                yield preset, key


@pytest.mark.parametrize("preset, key", sorted(set(_vector_keys())))
def test_a_number_for_a_list_is_refused_naming_key_and_source(tmp_path, preset, key):
    msg = _refused([f"{key}=-60"], preset=preset)
    assert msg.startswith(f"--set: {key}: must be a list of ") and msg.endswith("got -60")
    section, name = key.split(".", 1) if "." in key else (None, key)
    f = tmp_path / "one.toml"
    if section is None:
        f.write_text(f'preset = "{preset}"\n{name} = -80.0\n')
    elif "." in name:  # a point of a table-valued parameter: the table replaces the preset's whole
        table, point = name.split(".")
        f.write_text(f'preset = "{preset}"\n[{section}]\n{table} = {{ {point} = -80.0 }}\n')
    else:
        f.write_text(f'preset = "{preset}"\n[{section}]\n{name} = -80.0\n')
    assert _refused(preset=None, config=f).startswith(f"{f}: {key}: must be a list of ")


def test_single_number_weights_and_velocity_as_in_the_issue():
    assert _refused(["design.weights=0.4"]) == "--set: design.weights: must be a list of 3 numbers >= 0, got 0.4"
    assert _refused(["air.velocity_mps=-60"]) == "--set: air.velocity_mps: must be a list of 3 numbers [x, y, z], got -60"


# ---------------------------------------------------------------- item 21: strict types

def _scalar_keys(kind):
    for preset in available_presets():
        for key, value in _leaves(_preset_tree(preset)):
            if isinstance(value, kind) and not isinstance(value, bool) and key != "name":
                yield preset, key


@pytest.mark.parametrize("preset, key", sorted(set(_scalar_keys((int, float)))))
@pytest.mark.parametrize("bad, shown", [("true", "true"), ('"4"', '"4"')])
def test_booleans_and_strings_are_not_numbers(preset, key, bad, shown):
    msg = _refused([f"{key}={bad}"], preset=preset)
    assert msg.startswith(f"--set: {key}: must be a ") and msg.endswith(f"got {shown}")


def test_booleans_in_a_config_and_in_vectors(tmp_path):
    f = tmp_path / "b.toml"
    f.write_text("[robot]\npb_m = true\n")
    assert _refused(config=f) == f"{f}: robot.pb_m: must be a number, got true"
    assert _refused(["mission.min_detections=true"]) == "--set: mission.min_detections: must be a whole number, got true"
    assert _refused(["mission.min_detections=5.0"]) == "--set: mission.min_detections: must be a whole number, got 5.0"
    assert _refused(["air.velocity_mps=[-80, false, 0]"]).startswith("--set: air.velocity_mps[1]: must be a number")


def test_integers_are_numbers():
    p = load_params("paper", overrides=["robot.span_x_m=4", "analysis.ctll_levels_N=[0, 500, 1000]"])
    assert p.robot.span_x_m == 4.0 and type(p.robot.span_x_m) is float
    assert p.analysis.ctll_levels_N == (0.0, 500.0, 1000.0)
    assert type(p.mission.min_detections) is int


def test_strict_aliases_are_exported_for_other_validators():
    assert validate_value(StrictFloat, 4, "compute.ctll_step_N", "s.toml") == 4.0
    with pytest.raises(ParameterError, match=r"^s\.toml: compute\.ctll_step_N: must be a number, got true$"):
        validate_value(StrictFloat, True, "compute.ctll_step_N", "s.toml")
    with pytest.raises(ParameterError, match=r"^s\.toml: compute\.mission: must be true or false, got \"no\"$"):
        validate_value(StrictBool, "no", "compute.mission", "s.toml")
    with pytest.raises(ParameterError, match=r"^s\.toml: compute\.mission_runs: must be a whole number, got 2\.0$"):
        validate_value(StrictInt, 2.0, "compute.mission_runs", "s.toml")


# ---------------------------------------------------------------- items 4 and 25: what a configuration implies

@pytest.mark.parametrize("step", [0.4, 0.3, 0.25, 0.2, 0.15, 0.1])
def test_grid_size_estimate_is_the_grid_size(paper, step):
    """The closed-form count of the validation equals the size of the grid actually built."""
    ws = paper.workspace.model_copy(update={"grid_step_m": step})
    p = paper.model_copy(update={"workspace": ws})  # unvalidated: only the grid matters here
    w = workload(p)
    assert w["grid_points_exact"] and w["grid_points"] == workspace_grid(p).shape[0]


def test_grid_size_estimate_other_geometry(paper):
    r = paper.robot.model_copy(update={"rod_length_min_m": 0.5, "rod_length_max_m": 9.0})
    ws = paper.workspace.model_copy(update={"grid_step_m": 0.3, "z_min_m": 0.2, "rope_angle_max_deg": 45.0})
    p = paper.model_copy(update={"robot": r, "workspace": ws})
    assert workload(p)["grid_points"] == workspace_grid(p).shape[0]


def test_fine_grid_refused_with_its_size_before_any_work():
    msg = _refused(["workspace.grid_step_m=0.05"])
    assert msg.startswith("--set: workspace.grid_step_m: ") and "661214" not in msg
    assert "6.612e+05 grid points x 3825 interception-space points" in msg and "56.5 GiB" in msg
    t0 = time.perf_counter()
    msg = _refused(["workspace.grid_step_m=1e-6"])
    assert time.perf_counter() - t0 < 5  # estimated, never built (the lattice would be 1.3e13 GiB)
    assert msg.startswith("--set: workspace.grid_step_m: ") and "limit 2 GiB" in msg and "1.29e+13 GiB" in msg


def test_long_rod_refused_naming_it():
    msg = _refused(["robot.rod_length_max_m=60"])
    assert msg.startswith("--set: robot.rod_length_max_m: ") and "point solutions per design database" in msg


def test_accepted_sets_stay_within_the_bounds(paper):
    p = load_params("paper", overrides=["workspace.grid_step_m=0.1"])
    w = workload(p)
    assert w["grid_points"] == 82999 and w["centre_search_bytes"] <= MAX_ARRAY_BYTES


def test_reference_centre_off_the_lattice_is_refused_before_the_database():
    """grid_step 0.3: the issue's case (after making the interception size whole steps of 0.3 m)."""
    msg = _refused(["workspace.grid_step_m=0.3", "workspace.interception_size_m=[0.3, 0.9, 1.2]"])
    assert msg.startswith("--set: workspace.grid_step_m: design.reference_center_m: [4.6, 0.0, 3.1] is not an "
                          "interception-space centre")
    assert "nearest: " in msg
    # the interception size of the preset is not whole steps of 0.3 m: refused, not silently resized
    assert _refused(["workspace.grid_step_m=0.3"]).startswith("--set: workspace.grid_step_m: l_x = 0.4 m of "
                                                              "workspace.interception_size_m is not a whole number")


@pytest.mark.parametrize("overrides", [[], ["workspace.grid_step_m=0.3", "workspace.interception_size_m=[0.3, 0.9, 1.2]",
                                            "design.reference_center_m=[4.65, 0.15, 3.1]"]])
def test_reference_centre_rule_agrees_with_the_centres_of_the_workspace(paper, overrides):
    """Every interception centre the workspace computes is accepted; points off those centres are refused."""
    p = load_params("paper", overrides=overrides)
    C = interception_centers(p)
    for c in C[:: max(1, len(C) // 60)]:
        assert np.allclose(p.replace(**{"design.reference_center_m": c.tolist()}).design.reference_center_m, c)
    s = p.workspace.grid_step_m
    for c in C[:: max(1, len(C) // 20)]:
        for shift in ([s / 2, 0, 0], [0, s / 2, 0], [0, 0, s / 2], [0, 0, 50 * s]):
            cand = (c + shift).tolist()
            if np.any(np.all(np.isclose(C, cand), 1)):
                continue
            with pytest.raises(ParameterError, match=r"^replace\(\): design\.reference_center_m: "):
                p.replace(**{"design.reference_center_m": cand})


def test_validation_stays_cheap():
    load_params("paper")
    t0 = time.perf_counter()
    for _ in range(10):
        load_params("paper")
    assert (time.perf_counter() - t0) / 10 < 0.25  # measured ~1-2 ms; generous for a loaded machine


# ---------------------------------------------------------------- item 26: refused early and named

@pytest.mark.parametrize("preset, override, start", [
    ("paper", "design.weights=[0, 0, 0]", "--set: design.weights: need a positive weight"),
    ("paper", "design.weights=[0.4, -0.2, 0.4]", "--set: design.weights[1]: must be >= 0, got -0.2"),
    ("paper", "design.reference_center_m=[9.0, 0.0, 3.1]",
     "--set: design.reference_center_m: the interception space around [9.0, 0.0, 3.1] leaves the workspace"),
    ("paper", "robot.ctll_upper_N=900", "--set: robot.ctll_upper_N: 900 N is below the CTLL 1500 N of analysis.ctll_levels_N"),
    ("paper", "air.velocity_mps=[-80, 5, 0]", "--set: air.velocity_mps: the Appendix A rod fits"),
    ("paper", "air.velocity_mps=[80, 0, 0]", "--set: air.velocity_mps: the Appendix A rod fits"),
    ("paper", "workspace.reference_points_m={C1 = [0.0, 0.0, 9.0]}",
     "--set: workspace.reference_points_m.C1: [0.0, 0.0, 9.0] is outside the workspace: |P| = 9 m > robot.rod_length_max_m"),
    ("paper-cable-test", "cable_test.end_force_direction=[0, 0, 0]",
     "--set: cable_test.end_force_direction: must be a non-zero direction"),
    ("paper-cable-test", "cable_test.end_force_direction=[0, 0, 2]", "--set: cable_test.end_force_direction: must not be vertical"),
    ("paper-cable-test", "cable_test.table1_speeds_mps=[]", "--set: cable_test.table1_speeds_mps: must be a list of one or more"),
    ("paper-cable-test", "cable_test.table2_tensions_kN=[]", "--set: cable_test.table2_tensions_kN: must be a list of one or more"),
    ("paper-cable-test", "cable_test.table2_tensions_kN=[0.5, -0.7]", "--set: cable_test.table2_tensions_kN[1]: must be > 0"),
    ("paper-cable-test", "gravity_mps2=[0, 0, 0]", "--set: gravity_mps2: must not be zero for the cable test"),
    ("paper", "mission.closing_speed_mps=1e-6", "--set: mission.closing_speed_mps: one run would take 9e+08 time steps"),
    ("paper", "mission.initial_offset_rms_m=[0.1, -0.2]", "--set: mission.initial_offset_rms_m[1]: must be >= 0"),
    ("paper", "workspace.z_min_m=7", "--set: workspace.z_min_m: the workspace has no grid point"),
])
def test_inconsistent_values_are_refused_before_any_work(preset, override, start):
    assert _refused([override], preset=preset).startswith(start)


def test_upper_limit_below_reference_ctll(tmp_path):
    f = tmp_path / "u.toml"
    f.write_text("[robot]\nctll_upper_N = 1200\n[analysis]\nctll_levels_N = [0, 500, 1000]\n[design]\nreference_ctll_N = 1300\n")
    assert _refused(config=f).startswith(f"{f}: robot.ctll_upper_N: 1200 N is below the CTLL 1300 N of design.reference_ctll_N")


def test_reference_ctll_need_not_be_a_level():
    p = load_params("paper", overrides=["design.reference_ctll_N=950"])
    assert 950 not in p.analysis.ctll_levels_N and p.design.reference_ctll_N == 950


def test_malformed_overrides_and_files_are_named(tmp_path):
    assert _refused(["=1"]) == "--set '=1': no key before '=' (expected section.key=value)"
    assert _refused(["robot..pb_m=1"]).startswith("--set: 'robot..pb_m': malformed key")
    assert _refused(["robot=0.9"]).startswith("--set: robot: a section")
    f = tmp_path / "latin1.toml"
    f.write_bytes("[robot]\npb_m = 0.9  # |PB| \u00e0 vue\n".encode("latin-1"))
    assert _refused(config=f).startswith(f"{f}: not UTF-8 text")
    assert _refused(config=tmp_path) == f"{tmp_path}: is a directory, not a TOML file"


# ---------------------------------------------------------------- item 28: one merge rule

def test_set_section_merges_like_a_config_file(tmp_path):
    f = tmp_path / "r.toml"
    f.write_text("[robot]\npb_m = 0.9\n")
    by_file = load_params(config=f)
    by_set = load_params("paper", overrides=["robot={pb_m = 0.9}"])
    assert by_set == by_file and by_set.robot.span_x_m == 4.0


def test_empty_tables(tmp_path):
    f = tmp_path / "e.toml"
    f.write_text("[robot]\n")
    assert _refused(config=f) == f"{f}: robot: empty section table (give its keys, or leave it out)"
    f.write_text("[robots]\n")
    assert _refused(config=f) == f"{f}: robots: unknown key"
    assert _refused(["robot={}"]) == "--set: robot: empty section table (give its keys, or leave it out)"


def test_table_valued_parameter_replaces_whole(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[workspace]\nreference_points_m = { C9 = [0.0, 0.0, 5.7] }\n")
    assert load_params(config=f).workspace.reference_points_m == {"C9": (0.0, 0.0, 5.7)}
    q = load_params("paper", overrides=["workspace.reference_points_m.C1=[4.4, 0.0, 2.5]"])
    assert q.workspace.reference_points_m["C1"] == (4.4, 0.0, 2.5) and set(q.workspace.reference_points_m) == {"C1", "C2", "C3"}


def test_area_follows_the_diameter_unless_given(tmp_path, paper):
    p = load_params("paper", overrides=["cable.diameter_m=0.012"])
    assert p.cable.area_m2 == pytest.approx(math.pi * 0.012 ** 2 / 4, rel=1e-15)
    assert p.cable.EA == pytest.approx(1.6e9 * math.pi * 0.012 ** 2 / 4)
    q = load_params("paper", overrides=["cable.diameter_m=0.012", "cable.area_m2=9e-5"])
    assert q.cable.area_m2 == 9e-5
    f = tmp_path / "d.toml"
    f.write_text("[cable]\ndiameter_m = 0.008\n")
    assert load_params(config=f).cable.area_m2 == pytest.approx(math.pi * 0.008 ** 2 / 4, rel=1e-15)
    f.write_text("[cable]\ndiameter_m = 0.008\narea_m2 = 3e-5\n")  # a rope's metallic area, given with D
    assert load_params(config=f).cable.area_m2 == 3e-5
    # a later layer that sets only the diameter derives the area again
    assert load_params(config=f, overrides=["cable={diameter_m = 0.01}"]).cable.area_m2 == pytest.approx(math.pi * 1e-4 / 4)
    assert paper.replace(**{"cable.diameter_m": 0.02}).cable.area_m2 == pytest.approx(math.pi * 4e-4 / 4)
    assert paper.cable.area_m2 == 7.854e-5  # the preset's area is kept while its diameter is


# ---------------------------------------------------------------- item 11: messages name the key, not numpy

def test_messages_show_values_as_written_and_name_the_key(paper):
    msg = str(pytest.raises(ParameterError, paper.replace, **{"design.weights": np.zeros(3)}).value)
    assert msg == "replace(): design.weights: need a positive weight (all three are zero), got [0.0, 0.0, 0.0]"
    msg = str(pytest.raises(ParameterError, paper.replace, **{"robot.pb_m": np.float64(-1.0)}).value)
    assert msg == "replace(): robot.pb_m: must be >= 0, got -1.0"
    msg = str(pytest.raises(ValueError, interception_space, np.array([9.0, 0.0, 3.1]), paper).value)
    assert "np.float64" not in msg and "(9.0, 0.0, 3.1)" in msg


def test_source_is_the_layer_that_set_the_key(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text("[robot]\npb_m = -0.5\n")
    assert _refused(config=f, overrides=["robot.span_x_m=5"]).startswith(f"{f}: robot.pb_m: must be >= 0")
    f.write_text("[robot]\npb_m = 0.5\n")
    assert _refused(config=f, overrides=["robot.span_x_m=-5"]).startswith("--set: robot.span_x_m: must be > 0")


def test_area_cannot_exceed_the_cable_section():
    msg = _refused(["cable.diameter_m=0.008", "cable.area_m2=7.854e-5"])
    assert msg.startswith("--set: cable.area_m2: 7.854e-05 m^2 exceeds the full section pi D^2/4 = 5.027e-05 m^2")


def test_unknown_base_preset_in_a_file_names_the_file(tmp_path):
    f = tmp_path / "base.toml"
    f.write_text('preset = "papr"\n')
    assert _refused(preset=None, config=f).startswith(f"{f}: preset: unknown preset 'papr'")
    f.write_text("preset = true\n")
    assert _refused(preset=None, config=f) == f"{f}: preset: must be a preset name, got true"


# ---------------------------------------------------------------- fuzz: any value for any key

_KEYS = sorted({key for preset in available_presets() for key, _ in _leaves(_preset_tree(preset)) if key != "name"})
_junk = st.recursive(
    st.none().map(lambda _: "nan") | st.booleans().map(lambda b: "true" if b else "false")
    | st.integers(-10**30, 10**30).map(str) | st.sampled_from(["1e400", "-inf", "1e-300", "0", "-0.0", '"x"', "{}", "[]"])
    | st.floats(allow_nan=True, allow_infinity=True).map(repr),
    lambda inner: st.lists(inner, max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]")
    | st.dictionaries(st.sampled_from(["a", "C1", "pb_m"]), inner, max_size=2).map(
        lambda d: "{" + ", ".join(f"{k} = {v}" for k, v in d.items()) + "}"),
    max_leaves=6)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(_KEYS), raw=_junk, preset=st.sampled_from(["paper", "paper-cable-test"]))
def test_any_value_for_any_key_is_accepted_or_refused_naming_it(key, raw, preset):
    try:
        load_params(preset, overrides=[f"{key}={raw}"])
    except ParameterError as exc:
        msg = str(exc)
        assert msg.startswith("--set: ") and "\n" not in msg and "np.float64" not in msg
        assert key.split(".")[0] in msg


# ---------------------------------------------------------------- issue 14: the caught UAV, tension limit, rod inertia

def test_issue14_keys_load_with_their_defaults():
    p = load_params("paper")
    assert (p.uav.mass_kg, p.uav.drag_area_m2, p.uav.lift_fraction) == (20.0, 0.05, 0.0)
    assert p.analysis.safety_factor == 5.0 and p.robot.end_effector_mass_kg == 5.0
    assert p.robot.rod_mass_spread == pytest.approx(1 / 3, abs=1e-15)
    assert p.tension_limit_N == pytest.approx(12.9e3 / 5.0, rel=1e-15)
    with pytest.raises(ParameterError, match="lacks section"):
        load_params("paper-cable-test").tension_limit_N  # no [analysis]: no tension limit


@pytest.mark.parametrize("override, start", [
    ("uav.lift_fraction=1.5", "--set: uav.lift_fraction: must be <= 1, got 1.5"),
    ("uav.lift_fraction=-0.1", "--set: uav.lift_fraction: must be >= 0, got -0.1"),
    ("uav.mass_kg=0", "--set: uav.mass_kg: must be > 0, got 0"),
    ("uav.drag_area_m2=-1", "--set: uav.drag_area_m2: must be >= 0, got -1"),
    ("uav.mass_kg=true", "--set: uav.mass_kg: must be a number, got true"),
    ("analysis.safety_factor=1", "--set: analysis.safety_factor: must be > 1, got 1"),
    ("analysis.safety_factor=0.5", "--set: analysis.safety_factor: must be > 1, got 0.5"),
    ("robot.rod_mass_spread=1.2", "--set: robot.rod_mass_spread: must be <= 1, got 1.2"),
    ("robot.end_effector_mass_kg=-5", "--set: robot.end_effector_mass_kg: must be >= 0, got -5"),
    ("uav.wingspan_m=3", "--set: uav.wingspan_m: unknown key (keys of [uav]: mass_kg, drag_area_m2, lift_fraction)"),
    # the breaking strength, and the limit it gives, must exceed the largest CTLL used
    ("cable.breaking_strength_N=1500",
     "--set: cable.breaking_strength_N: 1500 N is not above the CTLL 1500 N of analysis.ctll_levels_N"),
    ("cable.breaking_strength_N=-5", "--set: cable.breaking_strength_N: must be > 0, got -5"),
])
def test_issue14_bad_values_are_refused_naming_the_key(override, start):
    assert _refused([override]).startswith(start)


def test_breaking_strength_against_the_reference_ctll_and_a_file(tmp_path):
    f = tmp_path / "weak.toml"
    f.write_text("[cable]\nbreaking_strength_N = 1000\n[analysis]\nctll_levels_N = [0, 500]\n"
                 "[design]\nreference_ctll_N = 1000\n")
    assert _refused(config=f).startswith(f"{f}: cable.breaking_strength_N: 1000 N is not above the CTLL 1000 N of "
                                         "design.reference_ctll_N")
    # a tension limit below the CTLL is a design that holds nothing (the capacity margin says so), not bad input
    assert load_params("paper", overrides=["analysis.safety_factor=9"]).tension_limit_N == pytest.approx(12900 / 9)
    f.write_text("[uav]\nlift_fraction = true\n")
    assert _refused(config=f) == f"{f}: uav.lift_fraction: must be a number, got true"
    # the cable test's set has no CTLL: any positive strength will do
    assert load_params("paper-cable-test", overrides=["cable.breaking_strength_N=10"]).cable.breaking_strength_N == 10
