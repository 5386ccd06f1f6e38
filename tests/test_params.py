import math

import pytest

from aircdpr.params import ParameterError, available_presets, load_params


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
    ('[robot]\nrod_length_max_m = 1.0\n', "robot"),
])
def test_bad_values_are_refused_naming_key_and_file(tmp_path, text, key):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as exc:
        load_params(config=f)
    assert key in str(exc.value) and "bad.toml" in str(exc.value)


def test_malformed_file_and_unknown_preset(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[cable\ndiameter_m = 1\n")
    with pytest.raises(ParameterError, match="broken.toml: malformed TOML"):
        load_params(config=f)
    with pytest.raises(ParameterError, match="unknown preset 'nope'"):
        load_params("nope")
    with pytest.raises(ParameterError, match="file not found"):
        load_params(config=tmp_path / "missing.toml")
    with pytest.raises(ParameterError, match="unknown key 'nosection.x'"):
        load_params("paper", overrides=["nosection.x=1"])


def test_params_are_frozen(paper):
    with pytest.raises(Exception):
        paper.robot.pb_m = 1.0  # type: ignore[misc]
    assert math.isclose(paper.replace(**{"robot.pb_m": 0.7}).robot.pb_m, 0.7)
