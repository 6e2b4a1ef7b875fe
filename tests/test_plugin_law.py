"""A law is one file plus one registration line: the law below, defined only here, runs on
the CPU and under the CUDA simulator (or a GPU) with nothing else added; and the registry
alone puts a law into the case files."""

import dataclasses

import numpy as np
import pytest
from numba import njit

from debrismps.case import parse_case
from debrismps.cuda.device import device_status
from debrismps.kinds import FLUID, Kind
from debrismps.rheology import LAWS
from debrismps.rheology.base import Rheology
from debrismps.solver.assemble import assemble, build_rheology
from debrismps.solver.backends import BACKENDS
from debrismps.solver.declare import ParticleField, ParticlePass, ParticleSet

U0 = 0.2  # m/s
RATE = 50.0  # 1/s
DT = 1e-4  # s
STEPS = 6


@njit(inline="always", cache=True)
def is_moving_fluid_at(kind, velocity, i):
    return kind[i] == FLUID and velocity[i, 0] != 0.0


@njit(inline="always", cache=True)
def linear_drag_at(velocity, drag_rate, acceleration, speed, i):
    """a_i += -k u_i; keeps |u_x,i| in a field of the law and returns it (for its largest)."""
    for a in range(3):
        acceleration[i, a] -= drag_rate * velocity[i, a]
    speed[i] = abs(velocity[i, 0])
    return speed[i]


class LinearDrag(Rheology):
    """A linear drag a = -k u on the moving fluid particles: a set, a field, a reduction."""

    name = "linear_drag"
    passes = (ParticlePass("drag", linear_drag_at, "moving",
                           ("velocity", "drag_rate", "acceleration", "speed"),
                           reduce=("max",)),)
    sets = (ParticleSet("moving", is_moving_fluid_at, ("kind", "velocity")),)
    fields = (ParticleField("speed"),)

    def __init__(self, rate: float):
        self.rate = rate
        self.largest_speed = 0.0

    @classmethod
    def from_case(cls, case):
        raise NotImplementedError("built directly by the test")

    def constants(self, kernel, domain, cutoff):
        return {"drag_rate": self.rate}

    def after_step(self, results):
        (self.largest_speed,) = results["drag"]

    def max_kinematic_viscosity(self):
        return 0.0


def channel(backend: str):
    """Fluid at rest between plates, periodic in x and y, no gravity: set moving at U0
    along x, only the drag changes its velocity (the lattice's pressure gradient along x
    cancels by symmetry, and no pair is within the collision distance)."""
    return parse_case({
        "geometry": {"type": "channel", "length": 0.006, "width": 0.006, "gap": 0.004},
        "particles": {"d0": 0.001}, "gravity": {"magnitude": 0.0},
        "numerics": {"sound_speed": 2.0, "fixed_dt": DT, "backend": backend},
        "time": {"end_time": 1.0}})


def run_drag(backend: str):
    parts = assemble(channel(backend))
    fluid = parts.state.kind == Kind.FLUID
    parts.state.velocity[fluid, 0] = U0
    law = LinearDrag(RATE)
    stepper = BACKENDS[backend](dataclasses.replace(parts, rheology=law))
    for _ in range(STEPS):
        stepper.step()
    return stepper, law


def backends():
    usable, why = device_status()
    return ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(not usable, reason=why))]


@pytest.mark.parametrize("backend", backends())
def test_a_law_defined_here_runs_on_each_backend(backend):
    # Symplectic Euler on du/dt = -k u: u_N = U0 (1 - k dt)^N exactly, to round-off
    # (1e-12 relative: 6 steps of products of numbers near 1).
    stepper, law = run_drag(backend)
    state = stepper.state
    fluid = state.kind == Kind.FLUID
    expected = U0 * (1.0 - RATE * DT) ** STEPS
    assert np.abs(state.velocity[fluid, 0] / expected - 1.0).max() < 1e-12
    # The law's reduction: the largest |u_x| it saw in the last step, before that step's drag.
    assert law.largest_speed == pytest.approx(U0 * (1.0 - RATE * DT) ** (STEPS - 1),
                                              rel=1e-12)
    assert stepper.passes_per_step == 2  # its pass visits no neighbours


@pytest.mark.parametrize("name", list(LAWS))
def test_registry_is_what_case_files_know(name):
    # A registered law's settings are the [rheology] section of its name, and
    # ``build_rheology`` makes the law from them: the registration line is the only link.
    law = LAWS[name]
    raw = {"geometry": {"type": "channel", "length": 0.008, "width": 0.006, "gap": 0.006},
           "particles": {"d0": 0.001}, "rheology": {"law": name}, "time": {"end_time": 1.0}}
    case = parse_case(raw)
    assert isinstance(case.rheology, law.settings)
    assert isinstance(build_rheology(case), law)
