"""Particle kinds (METHOD §7), stored as small integers in the state arrays."""

from enum import IntEnum


class Kind(IntEnum):
    FLUID = 0
    WALL_NOSLIP = 1
    WALL_SLIP = 2
    INLET = 3
    REMOVED = 4


# Plain ints for use inside numba kernels, where IntEnum members are not constants.
FLUID = int(Kind.FLUID)
WALL_NOSLIP = int(Kind.WALL_NOSLIP)
WALL_SLIP = int(Kind.WALL_SLIP)
INLET = int(Kind.INLET)
REMOVED = int(Kind.REMOVED)

KIND_NAMES = {int(k): k.name.lower() for k in Kind}
