"""Bad case files and command lines: one clear message, exit code 2, no traceback, and an
existing result left untouched."""

from pathlib import Path

import pytest

from debrismps.cli import main

EXAMPLES = Path(__file__).parent.parent / "examples"
DAM = (EXAMPLES / "dam_break.toml").read_text()
FLUME = (EXAMPLES / "flume_water.toml").read_text()


def swap(text, old, new):
    assert old in text, old
    return text.replace(old, new)


# (id, case text or None for the shipped example, extra files, extra arguments, expected words)
TABLE = [
    ("not-toml", "[geometry\nlength = 1", {}, [], "not valid TOML"),
    ("binary", b"\xff\xfe\x00", {}, [], "not UTF-8"),
    ("misspelt-key", swap(DAM, "column_height", "colum_height"), {}, [], "did you mean 'column_height'"),
    ("unknown-section", DAM + "\n[wind]\nspeed = 3\n", {}, [], "wind: is not a known key"),
    ("wrong-type", swap(DAM, "d0 = 0.01 ", 'd0 = "fine" '), {}, [], "particles.d0"),
    ("nan", swap(DAM, "d0 = 0.01 ", "d0 = nan "), {}, [], "finite number"),
    ("inf", swap(DAM, "end_time = 0.3", "end_time = inf"), {}, [], "finite number"),
    ("negative-d0", swap(DAM, "d0 = 0.01 ", "d0 = -0.01 "), {}, [], "greater than 0"),
    ("zero-length", swap(DAM, "length = 0.6 ", "length = 0.0 "), {}, [], "geometry.length"),
    ("slope-90", swap(DAM, "slope_deg = 0.0", "slope_deg = 90.0"), {}, [], "less than 90"),
    ("fluid-outside", swap(DAM, "column_length = 0.1 ", "column_length = 0.9 "), {}, [], "inside the tank"),
    ("vanishing-d0", swap(DAM, "d0 = 0.01 ", "d0 = 1e-200 "), {}, [], "gives about inf particles"),
    ("too-large", swap(DAM, "d0 = 0.01 ", "d0 = 0.00002 "), {}, [], "GiB"),
    ("bad-law", swap(DAM, 'law = "newtonian"', 'law = "bingham"'), {}, [], "does not match any of the expected tags"),
    ("bad-choice", swap(DAM, "sound_speed = 22.0", 'sound_speed = 22.0\npressure_gradient = "avg"'), {}, [], "numerics.pressure_gradient"),
    ("tsubaki-c", swap(DAM, 'law = "newtonian"\nkinematic_viscosity = 1.0e-6', 'law = "tsubaki"\nC = 0.6'), {}, [], "below C_star"),
    ("deep-inflow", swap(FLUME, "discharge = 0.0035", "discharge = 0.05"), {}, [], "deeper than geometry.side_wall_height"),
    ("two-sources", swap(FLUME, "discharge = 0.0035", "discharge = 0.0035\ndepth = 0.05"), {}, [], "exactly one of"),
    ("no-inflow", FLUME.replace("[inflow]\nvelocity = 1.0\ndischarge = 0.0035\n", ""), {}, [], "needs an [inflow]"),
    ("hydrograph-missing", swap(FLUME, "discharge = 0.0035", 'hydrograph = "none.csv"'), {}, [], "inflow.hydrograph"),
    ("hydrograph-bad-row", swap(FLUME, "discharge = 0.0035", 'hydrograph = "q.csv"'),
     {"q.csv": "t,q\n0,0.001\n1,x\n"}, [], "expected two numbers"),
    ("hydrograph-negative", swap(FLUME, "discharge = 0.0035", 'hydrograph = "q.csv"'),
     {"q.csv": "0,0.001\n1,-0.001\n"}, [], "negative"),
    ("bool-for-number", swap(FLUME, "velocity = 1.0", "velocity = true"), {}, [], "inflow.velocity: Input should be a valid number"),
    ("number-for-bool", swap(DAM, "[output]", "[output]\nsnapshots = 1"), {}, [], "output.snapshots: Input should be a valid boolean"),
    ("set-bool-for-number", None, {}, ["--set", "particles.d0=true"], "particles.d0: Input should be a valid number"),
    ("hydrograph-nul-byte", swap(FLUME, "discharge = 0.0035", 'hydrograph = "q\\u0000.csv"'), {}, [], "inflow.hydrograph = 'q\\x00.csv' is not a path"),
    ("hydrograph-typo-in-line-1", swap(FLUME, "discharge = 0.0035", 'hydrograph = "q.csv"'),
     {"q.csv": "0,0.001x\n1,0.002\n"}, [], "q.csv:1: expected two numbers"),
    ("hydrograph-after-the-run", swap(FLUME, "discharge = 0.0035", 'hydrograph = "q.csv"'),
     {"q.csv": "1765000000,0.001\n1765000001,0.002\n"}, [], "not before the end of the run"),
    ("flume-narrower-than-a-particle", swap(FLUME, "width = 0.07", "width = 0.002"), {}, [], "geometry.width = 0.002 m is less than two particles"),
    ("periodic-too-thin", swap(DAM, "width = 0.06 ", "width = 0.04 "), {}, [], "periodic"),
    ("missing-file", None, {}, ["--case-name", "absent.toml"], "does not exist"),
    ("bad-end-time", None, {}, ["--end-time", "-1"], "must be a positive"),
    ("bad-d0", None, {}, ["--d0", "abc"], "not a number"),
    ("out-is-file", None, {"result.txt": "x"}, ["--out-name", "result.txt"], "not a directory"),
    ("out-not-writable", None, {}, ["--out", "/proc/debrismps"], "not writable"),
    ("out-not-empty", None, {}, ["--out-name", "existing"], "--force"),
    ("resume-without-checkpoint", None, {}, ["--resume-name", "existing"], "no checkpoint"),
    ("resume-and-force", None, {}, ["--resume-name", "existing", "--force"], "exclude each other"),
]


@pytest.mark.parametrize("name, text, files, extra, expected", TABLE, ids=[t[0] for t in TABLE])
def test_refused_cleanly(tmp_path, capsys, name, text, files, extra, expected):
    existing = tmp_path / "existing"
    existing.mkdir()
    (existing / "summary.json").write_text('{"status": "completed"}')
    for file, content in files.items():
        (tmp_path / file).write_text(content)
    case = tmp_path / "case.toml"
    if text is None:
        case.write_text(DAM)
    elif isinstance(text, bytes):
        case.write_bytes(text)
    else:
        case.write_text(text)
    args = ["run", str(case), "--quiet"]
    extra = list(extra)
    if "--case-name" in extra:
        args[1] = str(tmp_path / extra.pop(extra.index("--case-name") + 1))
        extra.remove("--case-name")
    for flag in ("--out-name", "--resume-name"):
        if flag in extra:
            target = str(tmp_path / extra.pop(extra.index(flag) + 1))
            extra[extra.index(flag)] = flag.replace("-name", "")
            extra.insert(extra.index(flag.replace("-name", "")) + 1, target)
    if "--out" not in extra and "--resume" not in extra:
        extra += ["--out", str(tmp_path / "new")]
    try:
        code = main(args + extra)
    except SystemExit as stop:  # argparse's own errors
        code = stop.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert expected in err, err
    assert "Traceback" not in err
    assert (existing / "summary.json").read_text() == '{"status": "completed"}'
    assert not (tmp_path / "new" / "summary.json").exists()
