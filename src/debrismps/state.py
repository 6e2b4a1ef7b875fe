"""The particle state: one array per field, every row one particle."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numba import njit, prange

from .kinds import KIND_NAMES, Kind

NO_WALL = -1  # ``ParticleState.wall`` of a particle that is not a wall's


@njit(parallel=True, cache=True)
def _gather(source, index, out):
    """out[k] = source[index[k]], rows of a 2-D array, on every thread: numpy's fancy index
    runs on one, and permuting the fields of 123 000 particles took 7.5-10 ms against 3."""
    for k in prange(index.shape[0]):
        row = index[k]
        for c in range(source.shape[1]):
            out[k, c] = source[row, c]


def gathered(array: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``array[index]`` along the first axis, as a new C-contiguous array."""
    source = np.ascontiguousarray(array).reshape(array.shape[0], -1)
    out = np.empty((index.shape[0], source.shape[1]), dtype=array.dtype)
    _gather(source, np.asarray(index, dtype=np.int64), out)
    return out.reshape((index.shape[0],) + array.shape[1:])


@dataclass
class ParticleState:
    position: np.ndarray  # (N, 3) float64, m
    velocity: np.ndarray  # (N, 3) float64, m/s
    kind: np.ndarray  # (N,) int8, a Kind
    normal: np.ndarray  # (N, 3) float64, unit normal into the fluid of a wall particle's wall, else 0
    pressure: np.ndarray  # (N,) float64, Pa
    number_density: np.ndarray  # (N,) float64
    id: np.ndarray  # (N,) int64, stable identity across reordering
    wall: np.ndarray  # (N,) int32, which named wall a wall particle belongs to, else NO_WALL
    wall_area: np.ndarray  # (N,) float64, m^2: the wall surface a wall particle of the first
    # layer stands for (its surface lies d0/2 out along its normal), 0 for any other

    @classmethod
    def from_arrays(cls, position, kind, normal=None, velocity=None, first_id: int = 0,
                    wall=None, wall_area=None):
        """Particles at ``position`` of ``kind``; ``wall``: one index into the geometry's
        wall names (``geometry.wall_names``) for every particle, or NO_WALL; ``wall_area``
        for every particle, or 0."""
        n = len(position)
        position = np.ascontiguousarray(position, dtype=np.float64).reshape(n, 3)
        return cls(
            position=position,
            velocity=(np.zeros((n, 3)) if velocity is None
                      else np.ascontiguousarray(velocity, dtype=np.float64).reshape(n, 3)),
            kind=np.ascontiguousarray(kind, dtype=np.int8).reshape(n),
            normal=(np.zeros((n, 3)) if normal is None
                    else np.ascontiguousarray(normal, dtype=np.float64).reshape(n, 3)),
            pressure=np.zeros(n),
            number_density=np.zeros(n),
            id=np.arange(first_id, first_id + n, dtype=np.int64),
            wall=np.broadcast_to(np.asarray(NO_WALL if wall is None else wall, dtype=np.int32),
                                 (n,)).copy(),
            wall_area=np.broadcast_to(np.asarray(0.0 if wall_area is None else wall_area,
                                                 dtype=np.float64), (n,)).copy(),
        )

    @classmethod
    def concatenate(cls, parts: list["ParticleState"]) -> "ParticleState":
        merged = cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                        for f in fields(cls)})
        merged.id = np.arange(merged.size, dtype=np.int64)
        return merged

    def extended(self, extra: "ParticleState") -> "ParticleState":
        """This state with ``extra``'s particles appended (identities kept)."""
        return ParticleState(**{f.name: np.concatenate([getattr(self, f.name), getattr(extra, f.name)])
                                for f in fields(ParticleState)})

    def checkpoint_state(self) -> dict[str, np.ndarray]:
        """Copies of every field, in storage order (the order the neighbour list was built in)."""
        return {f.name: np.array(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_checkpoint(cls, section: dict[str, np.ndarray]) -> "ParticleState":
        return cls(**{f.name: np.array(section[f.name], order="C") for f in fields(cls)})

    @property
    def size(self) -> int:
        return self.position.shape[0]

    def take(self, index: np.ndarray) -> None:
        """Keep the rows ``index`` (a permutation or a selection), in that order."""
        for f in fields(self):
            setattr(self, f.name, gathered(getattr(self, f.name), index))

    def counts(self) -> dict[str, int]:
        values, number = np.unique(self.kind, return_counts=True)
        found = dict(zip(values.tolist(), number.tolist()))
        return {KIND_NAMES[int(k)]: int(found.get(int(k), 0)) for k in Kind if k != Kind.REMOVED}

    def count(self, kind: Kind) -> int:
        return int(np.count_nonzero(self.kind == kind))
