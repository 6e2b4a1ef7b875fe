"""Exclusive prefix sum on the device: one pass per level of blocks, no host round trip."""

from __future__ import annotations

import numpy as np
from numba import cuda, int64

from .device import THREADS, blocks


@cuda.jit
def _scan_blocks(values, n, out, block_sums):
    """Exclusive scan of each block's slice of ``values[:n]`` into ``out``; the block's
    total into ``block_sums``."""
    buffer = cuda.shared.array(THREADS, int64)
    t = cuda.threadIdx.x
    i = cuda.blockIdx.x * THREADS + t
    value = values[i] if i < n else 0
    buffer[t] = value
    cuda.syncthreads()
    offset = 1
    while offset < THREADS:  # Hillis-Steele: log2(THREADS) rounds
        below = buffer[t - offset] if t >= offset else 0
        cuda.syncthreads()
        buffer[t] += below
        cuda.syncthreads()
        offset *= 2
    if i < n:
        out[i] = buffer[t] - value
    if t == THREADS - 1:
        block_sums[cuda.blockIdx.x] = buffer[t]


@cuda.jit
def _add_block_offsets(out, n, offsets):
    i = cuda.grid(1)
    if i < n:
        out[i] += offsets[i // THREADS]


@cuda.jit
def _copy_total(out, n, source, index):
    if cuda.grid(1) == 0:
        out[n] = source[index]


class Scan:
    """Reusable exclusive scan; keeps its scratch arrays between calls of the same size."""

    def __init__(self):
        self._scratch: dict[int, tuple] = {}

    def __call__(self, values, n: int, out) -> None:
        """out[k] = sum(values[:k]) for k = 0..n (``out`` holds n + 1 entries)."""
        count = blocks(n)
        sums, scanned = self._buffers(count)
        _scan_blocks[count, THREADS](values, n, out, sums)
        if count == 1:
            _copy_total[1, 1](out, n, sums, 0)
            return
        self(sums, count, scanned)
        _add_block_offsets[count, THREADS](out, n, scanned)
        _copy_total[1, 1](out, n, scanned, count)

    def _buffers(self, count: int):
        if count not in self._scratch:
            self._scratch[count] = (cuda.device_array(count, np.int64),
                                    cuda.device_array(count + 1, np.int64))
        return self._scratch[count]
