"""The shipped examples from the command line: listed with their descriptions, copied out with
their data files, run by name; unknown names get exit code 2 and the list of names."""

import json
import tomllib

import pytest

from debrismps import __version__
from debrismps.case import file_values, load_case
from debrismps.cli import main
from debrismps.rheology import LAWS
from debrismps.shipped_examples import EXAMPLES_DIR, data_files, example_names

NAMES = example_names()


def run_cli(args, capsys):
    try:
        code = main(args)
    except SystemExit as stop:  # argparse's --version and its own errors
        code = stop.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def test_version(capsys):
    code, out, _ = run_cli(["--version"], capsys)
    assert code == 0 and out.strip() == f"debrismps {__version__}"


def test_listing_names_each_example_with_the_description_in_its_file(capsys):
    code, out, _ = run_cli(["examples"], capsys)
    assert code == 0
    assert sorted(p.stem for p in EXAMPLES_DIR.glob("*.toml")) == NAMES
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    for name in NAMES:
        text = tomllib.loads((EXAMPLES_DIR / f"{name}.toml").read_text())["case"]["description"]
        assert text and lines[name].endswith(text), name


@pytest.mark.parametrize("name", NAMES)
def test_each_example_ships_the_data_files_it_names(name):
    for relative in data_files(name):
        assert (EXAMPLES_DIR / relative).is_file(), relative


def test_copy_writes_examples_with_their_data_files(tmp_path, capsys):
    with_data = [n for n in NAMES if data_files(n)]
    assert with_data, "no shipped example has a data file: the copy of data files is untested"
    names = [with_data[0], "dam_break"]
    code, out, _ = run_cli(["examples", "copy", *names, "--to", str(tmp_path / "mine")], capsys)
    assert code == 0
    expected = {f"{n}.toml" for n in names} | set(data_files(with_data[0]))
    assert {p.name for p in (tmp_path / "mine").iterdir()} == expected
    assert out.count("wrote") == len(expected)
    # The copy runs on its own data: its data files are the copied ones, not the package's.
    case = load_case(tmp_path / "mine" / f"{with_data[0]}.toml")
    named = file_values(case.model_dump())
    assert named and all(holder[key].startswith(str((tmp_path / "mine").resolve()))
                         for _, holder, key in named)


def test_copy_keeps_existing_files_unless_forced(tmp_path, capsys):
    target = tmp_path / "dam_break.toml"
    target.write_text("# mine\n")
    code, _, err = run_cli(["examples", "copy", "dam_break", "--to", str(tmp_path)], capsys)
    assert code == 2 and "--force" in err
    assert target.read_text() == "# mine\n"
    code, _, _ = run_cli(["examples", "copy", "dam_break", "--to", str(tmp_path), "--force"],
                         capsys)
    assert code == 0 and target.read_text() == (EXAMPLES_DIR / "dam_break.toml").read_text()


@pytest.mark.parametrize("args", [
    ["examples", "copy", "dam_break", "no_such_case", "--to", "{tmp}/out"],
    ["run", "no_such_case", "--out", "{tmp}/out"],
], ids=["copy", "run"])
def test_unknown_example_names_get_exit_2_and_the_names(tmp_path, capsys, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli([a.format(tmp=tmp_path) for a in args], capsys)
    assert code == 2
    assert "'no_such_case'" in err
    for name in NAMES:
        assert name in err
    assert not (tmp_path / "out").exists()


def test_copy_to_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    code, _, err = run_cli(["examples", "copy", "dam_break", "--to", str(tmp_path / "file")],
                           capsys)
    assert code == 2 and "not a directory" in err


SHORT = ["--end-time", "0.001", "--quiet", "--no-figures"]  # about ten steps


def test_run_by_name_and_a_file_of_that_name_wins(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run_cli(["run", "dam_break", "--out", "shipped", *SHORT], capsys)
    assert code == 0
    assert "using the shipped example 'dam_break'" in out
    summary = json.loads((tmp_path / "shipped" / "summary.json").read_text())
    assert summary["debrismps"] == __version__
    assert summary["case_file"] == str((EXAMPLES_DIR / "dam_break.toml").resolve())
    assert summary["case"]["case"]["name"] == "dam_break"
    assert summary["case"]["time"]["end_time"] == 0.001  # the case as it ran
    assert isinstance(summary["command_line"], list) and summary["command_line"]

    own = (EXAMPLES_DIR / "dam_break.toml").read_text().replace('name = "dam_break"',
                                                                 'name = "my_dam"')
    (tmp_path / "dam_break").write_text(own)
    code, out, _ = run_cli(["run", "dam_break", "--out", "local", *SHORT], capsys)
    assert code == 0
    assert "using the case file 'dam_break' here, not the shipped example" in out
    summary = json.loads((tmp_path / "local" / "summary.json").read_text())
    assert summary["case"]["case"]["name"] == "my_dam"
    assert summary["case_file"] == str((tmp_path / "dam_break").resolve())


@pytest.mark.parametrize("law", sorted(set(LAWS) - {"newtonian"}))
def test_each_law_runs_the_paper_flume(law, tmp_path, capsys):
    # every law of the package but the Newtonian one (flume_water) has its flume example,
    # flume_<law>, which runs by name on the CPU: the inflow releases particles into the
    # flume, and the law is the one named
    assert f"flume_{law}" in NAMES
    out = tmp_path / "run"
    code, _, _ = run_cli(["run", f"flume_{law}", "--out", str(out), "--d0", "0.01",
                          "--end-time", "0.02", "--quiet", "--no-figures"], capsys)
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["rheology"]["law"] == law
    assert summary["particles"]["released"] > 0 and summary["particles"]["fluid"] > 0
