"""Case files: good ones load, bad ones are refused with the key, the value and what is allowed."""

import subprocess
import sys
from pathlib import Path

import pytest

from debrismps.case import CaseError, estimate_particles, load_case, parse_case
from debrismps.cli import main
from debrismps.geometry import build

EXAMPLES = Path(__file__).parent.parent / "examples"


def base() -> dict:
    return {"geometry": {"type": "dam_break", "length": 0.4, "width": 0.06, "height": 0.3,
                         "column_length": 0.1, "column_height": 0.2, "periodic_y": True},
            "particles": {"d0": 0.01}, "time": {"end_time": 0.1}}


@pytest.mark.parametrize("name", sorted(p.stem for p in EXAMPLES.glob("*.toml")))
def test_examples_load_and_estimates_match_builders(name):
    case = load_case(EXAMPLES / f"{name}.toml")
    state, _ = build(case)
    # The estimate guards memory before allocation; it must be close to what is built.
    if case.geometry.type == "flume":  # the estimate counts the fluid still to come
        assert estimate_particles(case) >= state.size
    else:
        assert estimate_particles(case) == pytest.approx(state.size, rel=0.1)


@pytest.mark.parametrize("patch, expected", [
    ({"particles": {"d0": -0.01}}, ["particles.d0", "greater than 0", "-0.01"]),
    ({"particles": {"d0": 0.0}}, ["particles.d0", "greater than 0"]),
    ({"particles": {"d0": "small"}}, ["particles.d0", "valid number", "small"]),
    ({"particles": {"d0": float("nan")}}, ["particles.d0", "finite"]),
    ({"gravity": {"slope_deg": 90.0}}, ["gravity.slope_deg", "less than 90"]),
    ({"gravity": {"slope_dg": 15.0}}, ["gravity.slope_dg", "did you mean 'slope_deg'"]),
    ({"numerics": {"sound_sped": 22.0}}, ["numerics.sound_sped", "did you mean 'sound_speed'"]),
    ({"geometry": {"column_lenght": 0.1}}, ["geometry.column_lenght", "did you mean 'column_length'"]),
    ({"geometry": {"column_length": 0.5}}, ["column_length = 0.5", "inside the tank"]),
    ({"geometry": {"column_height": 0.35}}, ["column_height = 0.35", "inside the tank"]),
    ({"geometry": {"type": "volcano"}}, ["geometry", "tank", "dam_break", "channel"]),
    ({"geometry": {"width": 0.04}}, ["geometry.width = 0.04", "periodic", "cutoff"]),
    ({"particles": {"d0": 2e-5}}, ["particles.d0", "GiB", "larger d0"]),
    ({"time": {"end_time": -1}}, ["time.end_time", "greater than 0"]),
    ({"numerics": {"pressure_gradient": "average"}}, ["numerics.pressure_gradient", "min_pressure"]),
    ({"rheology": {"kinematic_viscosity": -1e-6}}, ["rheology.kinematic_viscosity"]),
    ({"output": {"interval": 0}}, ["output.interval", "greater than 0"]),
    ({"gravity": {"body_force": [0, 0]}}, ["gravity.body_force"]),
])
def test_bad_values_are_refused_with_the_key(patch, expected):
    raw = base()
    for section, values in patch.items():
        raw[section] = {**raw.get(section, {}), **values}
    with pytest.raises(CaseError) as error:
        parse_case(raw)
    for text in expected:
        assert text in str(error.value), (text, str(error.value))


def test_missing_section():
    raw = base()
    del raw["particles"]
    with pytest.raises(CaseError, match="particles: Field required"):
        parse_case(raw)


def test_not_toml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry\ntype = 'tank'")
    with pytest.raises(CaseError, match="not valid TOML"):
        load_case(bad)
    with pytest.raises(CaseError, match="does not exist"):
        load_case(tmp_path / "none.toml")


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "debrismps", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_cli_reports_user_errors_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[geometry]\ntype = "tank"\n')
    result = run_cli("run", str(bad), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "geometry.length: Field required" in result.stderr
    assert not (tmp_path / "out").exists()

    result = run_cli("run", str(EXAMPLES / "dam_break.toml"), "--out", str(tmp_path), "--d0", "-1")
    assert result.returncode == 2 and "must be a positive" in result.stderr


def test_existing_output_is_not_overwritten(tmp_path):
    (tmp_path / "keep.txt").write_text("precious")
    assert main(["run", str(EXAMPLES / "dam_break.toml"), "--out", str(tmp_path),
                 "--end-time", "0.001", "--quiet"]) == 2
    assert (tmp_path / "keep.txt").read_text() == "precious"
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["run", str(EXAMPLES / "dam_break.toml"), "--out", str(target), "--quiet"]) == 2
