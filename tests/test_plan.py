"""A pass's arguments are its rule's parameters, with only the renames declared; the step's
plan prints each pass and where each argument comes from."""

import re

import pytest
from numba import njit

from debrismps.cli import main
from debrismps.step.declare import ParticlePass, ParticleSet


@njit(cache=True)
def scaled_at(velocity, factor, speed_out, i):
    speed_out[i] = factor * velocity[i, 0]


@njit(cache=True)
def no_index(velocity, factor):
    return factor


def test_arguments_are_the_rules_parameters_with_the_renames():
    assert ParticlePass("p", scaled_at, "fluid").args == ("velocity", "factor", "speed_out")
    renamed = ParticlePass("p", scaled_at, "fluid", renames=(("speed_out", "speed"),))
    assert renamed.args == ("velocity", "factor", "speed")
    assert ParticleSet("s", scaled_at).args == ("velocity", "factor", "speed_out")


def test_a_rename_of_no_parameter_and_a_rule_without_i_are_refused():
    with pytest.raises(ValueError, match="spede"):
        ParticlePass("p", scaled_at, "fluid", renames=(("spede", "speed"),))
    with pytest.raises(ValueError, match="last parameter must be i"):
        ParticlePass("p", no_index, "fluid")


def test_plan_command_prints_every_pass_and_where_its_arguments_come_from(capsys):
    assert main(["plan", "uniform_bingham"]) == 0
    lines = capsys.readouterr().out.splitlines()
    text = "\n".join(lines)
    for name in ("viscosity", "variable_viscous", "predict", "collide_and_compress", "correct"):
        assert any(line.split()[1:2] == [name] for line in lines), name
    assert "position_work (as position_out)" in text
    assert re.search(r"viscoplastic_parameters +HerschelBulkley constant = "
                     r"\(25.0, 2.0, 1.0, 0.0, 2.0, inf, 0.001\)", text)
    assert re.search(r"viscosity +HerschelBulkley field", text)
    assert re.search(r"n0 +kernel = 22.8093", text)
    assert main(["plan", "no_such_case"]) == 2


def test_wall_pressure_from_the_fluid_is_a_pass_between_the_density_and_the_correction(capsys):
    assert main(["plan", "closed_tank", "--set", "numerics.wall_particle_pressure=fluid"]) == 0
    passes = [line.split()[1] for line in capsys.readouterr().out.splitlines()
              if line.split()[:1] == ["collision_density"] or " correct " in line]
    order = list(dict.fromkeys(passes))
    assert order.index("wall_pressure") == order.index("collide_and_compress") + 1
    assert main(["plan", "closed_tank"]) == 0
    assert "wall_pressure " not in capsys.readouterr().out
