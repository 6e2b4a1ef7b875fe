"""Fuzzing what a user writes: case files, sweep files and ``--set`` lines built from the real
schema with wrong, extreme and mixed-up values (hypothesis). Each must be either accepted and
able to take a step, or refused with exit code 2 and a message; anything else (a traceback,
another exit code) is a failure that hypothesis shrinks to its smallest example. An accepted
case file must moreover have taken no boolean for a number, nor a number for a boolean.

The command line runs as a user types it (``main``); only the run itself is replaced by one
step of the case's stepper (``one_step``), on the CPU (the CUDA backend's step is
``test_cuda.py``'s). An accepted case larger than ``STEPPED_PARTICLES`` is checked up to its
acceptance only, so that an extreme but legal size cannot take the CI budget.

CI runs the profile "ci" (``conftest.py``: a bounded, derandomised number of examples); a longer
search, with new random examples each time:

    .venv/bin/python -m pytest tests/test_fuzz.py --hypothesis-profile=fuzz-long
"""

import contextlib
import io
import math
import typing
from pathlib import Path
from unittest import mock

import tomli_w
from hypothesis import event, given
from hypothesis import strategies as st

from debrismps.case import Case, _models_in, estimate_particles, load_case, read_case_table
from debrismps.cli import main

EXAMPLES = Path(__file__).parent.parent / "examples"
STEPPED_PARTICLES = 40_000
# Small bases, each a different geometry, law or boundary (the flumes at 1 cm).
BASES = {name: read_case_table(EXAMPLES / f"{name}.toml", overrides)
         for name, overrides in [("dam_break", {}), ("film_newtonian", {}),
                                 ("hydrostatic_tank", {}), ("poiseuille", {}),
                                 ("sliding_layer", {}), ("uniform_tsubaki", {}),
                                 ("closed_tank_inclined", {}),
                                 ("flume_surge", {"particles.d0": 0.01}),
                                 ("flume_tsubaki", {"particles.d0": 0.01})]}


def schema_keys() -> list[str]:
    """Every ``section.key`` of every model a case admits (every geometry, every law)."""
    keys = set()
    for section, field in Case.model_fields.items():
        for model in _models_in(field.annotation):
            keys.update(f"{section}.{name}" for name in model.model_fields)
    return sorted(keys)


KEYS = schema_keys()
JUNK_KEYS = ["geometry.lenght", "wind.speed", "rheology", "time", "particles.d0.x", "x.y.z",
             "inflow.discharge", "inflow.hydrograph"]

scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-2**63, max_value=2**63 - 1),
    st.sampled_from([0, 1, 2, 3, -1, 4, 20, 100]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e-9, 1e-3, 0.005, 0.01, 0.02, 0.05, 0.1, 0.5,
                     0.55, 0.9, 1.0, 2.0, 15.0, 89.999, 90.0, 1e300, -1e-9, -1.0]),
    st.text(max_size=10),
    st.sampled_from(["flume", "tank", "dam_break", "channel", "slope_layer", "newtonian",
                     "tsubaki", "noslip", "slip", "cpu", "normal", "pair", "sum", "shear-only",
                     "none.csv", "", " "]),
)
values = st.one_of(scalars, st.lists(scalars, max_size=4),
                   st.dictionaries(st.sampled_from(["type", "law", "min", "max", "x"]), scalars,
                                   max_size=2))


def near(value) -> st.SearchStrategy:
    """Values close to a valid one: scaled, of the other numeric type, in a list, as text."""
    if isinstance(value, bool):
        return st.sampled_from([not value, int(value), str(value).lower()])
    if isinstance(value, (int, float)) and math.isfinite(value):
        return st.one_of(st.sampled_from([int(value), float(value), -value, [value],
                                          str(value)]),
                         st.floats(0.25, 4.0).map(lambda f: value * f))
    if isinstance(value, list) and value:
        return st.sampled_from([value[:-1], value + value[-1:], list(reversed(value)),
                                value[0]])
    return values


def mutated(base: dict, data) -> dict:
    """``base`` with one to three keys set to hostile values, to values near the valid ones,
    dropped, or set to another key's value (mixed up)."""
    table = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for _ in range(data.draw(st.integers(1, 3))):
        key = data.draw(st.sampled_from(KEYS + JUNK_KEYS), label="key")
        section, _, name = key.partition(".")
        how = data.draw(st.sampled_from(["value", "near", "near", "drop", "swap"]), label="how")
        current = (table.get(section) or {}).get(name) if isinstance(table.get(section),
                                                                      dict) else None
        if how == "drop":
            if name and isinstance(table.get(section), dict):
                table[section].pop(name, None)
            else:
                table.pop(section, None)
            continue
        if how == "swap":
            other = data.draw(st.sampled_from(KEYS), label="from")
            s, _, n = other.partition(".")
            value = (base.get(s) or {}).get(n, 0.0) if isinstance(base.get(s), dict) else 0.0
        elif how == "near" and current is not None:
            value = data.draw(near(current), label="near")
        else:
            value = data.draw(values, label="value")
        if not name:
            table[section] = value
        elif isinstance(table.get(section), dict):
            table[section][name] = value
        else:
            table[section] = {name: value}
    return table


def one_step(case, out, **kwargs) -> dict:
    """In place of ``run_case``: build the case's stepper and take one step."""
    from debrismps.backends import make_stepper

    if estimate_particles(case) > STEPPED_PARTICLES:
        event("accepted, too large to step here")
    else:
        if case.numerics.backend != "cpu":
            case = case.model_copy(update={"numerics": case.numerics.model_copy(
                update={"backend": "cpu"})})
        stepper = make_stepper(case)
        stepper.step(stepper.next_dt())
        assert math.isfinite(stepper.time) and stepper.time > 0
        event("accepted and stepped")
    return {"status": "completed", "message": "one step", "steps": 1, "wall_time_s": 0.0,
            "particle_steps_per_s": 0.0}


def outcome(args: list[str]) -> tuple[int, str]:
    """``debrismps ARGS`` with the run replaced by one step: its exit code and stderr."""
    err = io.StringIO()
    with mock.patch("debrismps.run.run_case", one_step), contextlib.redirect_stderr(err), \
            contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(args)
        except SystemExit as stop:  # argparse's own usage errors
            code = stop.code
    return code, err.getvalue()


def judge(code: int, err: str) -> None:
    assert code in (0, 2), (code, err)
    if code == 2:
        assert "error:" in err and "Traceback" not in err, err
        event("refused with exit 2")


def toml_text(table: dict) -> str:
    return tomli_w.dumps(table)


def written_base(data, factory, what: str,
                 change=lambda table: table) -> tuple[dict, dict, Path]:
    """One of the bases, drawn, ``change(base)`` and its case file in a new directory."""
    base = BASES[data.draw(st.sampled_from(sorted(BASES)), label="base")]
    table = change(base)
    path = factory.mktemp(what) / "case.toml"
    path.write_text(toml_text(table), encoding="utf-8")
    return base, table, path


def leaf_types(annotation) -> set[type]:
    """The types a field's annotation admits as a scalar (through unions, Annotated, Literal
    and containers)."""
    if isinstance(annotation, type):
        return {annotation}
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is typing.Literal:
        return {type(a) for a in args}
    return {t for a in args for t in leaf_types(a)}


def types_kept(table: dict, case_file: Path) -> None:
    """An accepted case took no boolean for a number and no number for a boolean."""
    case = load_case(case_file)
    for section, written in table.items():
        if not isinstance(written, dict):
            continue
        fields = type(getattr(case, section)).model_fields
        for key, value in written.items():
            kinds = leaf_types(fields[key].annotation)
            if isinstance(value, bool):
                assert bool in kinds, (section, key, value)
            elif isinstance(value, (int, float)):
                assert kinds & {int, float}, (section, key, value)


@given(data=st.data())
def test_fuzzed_case_files(tmp_path_factory, data):
    _, table, case_file = written_base(data, tmp_path_factory, "case",
                                       lambda base: mutated(base, data))
    code, err = outcome(["run", str(case_file), "--out", str(case_file.parent / "out"),
                         "--quiet", "--no-figures"])
    judge(code, err)
    if code == 0:
        types_kept(table, case_file)


def assignment(data, base: dict) -> str:
    """A ``--set`` argument: a real key or a junk one, a TOML value or raw text."""
    key = data.draw(st.one_of(st.sampled_from(KEYS + JUNK_KEYS), st.text(max_size=12)),
                    label="key")
    section, _, name = key.partition(".")
    current = (base.get(section) or {}).get(name) if isinstance(base.get(section), dict) \
        else None
    how = data.draw(st.sampled_from(["text", "value", "near", "near"]), label="how")
    if how == "text":
        value = data.draw(st.text(max_size=12), label="text")
    else:
        drawn = data.draw(near(current) if how == "near" and current is not None else values,
                          label="value")
        value = toml_text({"v": drawn}).partition("=")[2].strip()
    separator = data.draw(st.sampled_from(["=", "=", "=", "", "=="]), label="separator")
    return f"{key}{separator}{value}"


@given(data=st.data())
def test_fuzzed_set_lines(tmp_path_factory, data):
    base, _, case_file = written_base(data, tmp_path_factory, "set")
    sets = [item for _ in range(data.draw(st.integers(1, 3)))
            for item in ("--set", assignment(data, base))]
    judge(*outcome(["run", str(case_file), "--out", str(case_file.parent / "out"), "--quiet",
                    "--no-figures", *sets]))


def own_keys(base: dict) -> list[str]:
    return sorted(f"{section}.{name}" for section, table in base.items()
                  if isinstance(table, dict) for name in table)


def sweep_table(data, base_file: Path, base: dict) -> dict:
    table: dict = {"base": data.draw(st.sampled_from([str(base_file)] * 8 + [
        base_file.name, "", "\x00", str(base_file.parent), "missing.toml"]), label="base file")}
    table["design"] = data.draw(st.sampled_from(["grid", "one-at-a-time", "latin-hypercube",
                                                 "members", "random", 3]), label="design")
    keys = st.sampled_from(KEYS + JUNK_KEYS)
    if data.draw(st.booleans(), label="plausible"):  # the base's own keys, near its values
        key = data.draw(st.sampled_from(own_keys(base)), label="parameter")
        section, _, name = key.partition(".")
        near_values = st.lists(near(base[section][name]), min_size=1, max_size=2)
        if table["design"] == "members":
            table["members"] = [{key: v} for v in data.draw(near_values)]
        else:
            table["parameters"] = {key: data.draw(near_values)}
        if table["design"] == "latin-hypercube":
            table.update(samples=2, seed=1)
        return table
    if data.draw(st.booleans(), label="parameters"):
        entry = st.one_of(st.lists(values, max_size=3),
                          st.fixed_dictionaries({"min": scalars, "max": scalars},
                                                optional={"log": scalars}), scalars)
        table["parameters"] = data.draw(st.dictionaries(keys, entry, max_size=2))
    if data.draw(st.booleans(), label="members"):
        table["members"] = data.draw(st.lists(st.dictionaries(keys, values, max_size=2),
                                              max_size=2))
    for key in ("samples", "seed", "name"):
        if data.draw(st.booleans(), label=key):
            table[key] = data.draw(scalars)
    if data.draw(st.booleans(), label="set"):
        table["set"] = data.draw(st.dictionaries(keys, values, max_size=2))
    if data.draw(st.booleans(), label="metrics"):
        table["metrics"] = data.draw(st.fixed_dictionaries(
            {}, optional={"front_times": st.lists(scalars, max_size=2), "station": scalars,
                          "profile_time": scalars, "findings": scalars,
                          "readings": st.lists(st.sampled_from(["flow_depth_m",
                                                                "steady_after_s", "x"]),
                                               max_size=2)}))
    if data.draw(st.booleans(), label="targets"):
        table["targets"] = data.draw(st.lists(st.fixed_dictionaries(
            {"metric": st.sampled_from(["front_m@0.5", "flow_depth_m", "x"]), "value": scalars},
            optional={"weight": scalars, "scale": scalars}), max_size=2))
    return table


def members_step_once(sweep, base, members, *args) -> dict:
    """In place of running the members: the first member the case file accepts takes a
    step; the others are only validated (``refusal``)."""
    from debrismps.case import load_case
    from debrismps.sweep.runner import refusal

    accepted = [m for m in members if refusal(m, base) is None]
    if accepted:
        one_step(load_case(base, accepted[0].overrides), None)
    return {"members": []}


@given(data=st.data())
def test_fuzzed_sweep_files(tmp_path_factory, data):
    base, _, base_file = written_base(data, tmp_path_factory, "sweep")
    sweep_file = base_file.with_name("sweep.toml")
    sweep_file.write_text(toml_text(sweep_table(data, base_file, base)), encoding="utf-8")
    with mock.patch("debrismps.sweep.runner._run_members", members_step_once):
        judge(*outcome(["sweep", str(sweep_file), "--out", str(base_file.parent / "out"),
                        "--quiet"]))


def test_the_schema_walk_sees_every_section():
    """The fuzzers draw from every section and from the keys of every geometry and law."""
    assert {k.partition(".")[0] for k in KEYS} == set(Case.model_fields)
    assert "geometry.fluid_depth" in KEYS and "geometry.side_wall_height" in KEYS
    assert "rheology.kinematic_viscosity" in KEYS and "rheology.d_m" in KEYS
