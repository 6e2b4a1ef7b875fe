"""Stable counting sort of particles by an integer key, on the device.

Atomics count the particles of each key and hand each one a slot in its bucket; a prefix
sum turns the counts into bucket starts. Atomics hand out the slots in no fixed order, so the
first particle to arrive in each bucket then sorts the bucket by particle index (buckets are
cells of a few particles): the order is then the same as a stable CPU sort, run after run.
"""

from __future__ import annotations

import numpy as np
from numba import cuda

from .device import THREADS, blocks
from .scan import Scan

NO_KEY = -1  # a key no particle has: sort every bucket


@cuda.jit
def fill(array, value):
    i = cuda.grid(1)
    if i < array.shape[0]:
        array[i] = value


@cuda.jit
def _count_keys(keys, counts, slot):
    i = cuda.grid(1)
    if i < keys.shape[0]:
        slot[i] = cuda.atomic.add(counts, keys[i], 1)


@cuda.jit
def _scatter(keys, slot, bucket_start, order):
    i = cuda.grid(1)
    if i < keys.shape[0]:
        order[bucket_start[keys[i]] + slot[i]] = i


@cuda.jit
def _sort_buckets(keys, slot, bucket_start, order, unsorted_key):
    """Insertion sort of each bucket by particle index, by its first arrival."""
    i = cuda.grid(1)
    if i < keys.shape[0] and slot[i] == 0 and keys[i] != unsorted_key:
        first = bucket_start[keys[i]]
        last = bucket_start[keys[i] + 1]
        for a in range(first + 1, last):
            value = order[a]
            b = a - 1
            while b >= first and order[b] > value:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = value


class CountingSort:
    """Sorts up to ``capacity`` keys in ``0..buckets-1``; results in ``order`` (particle
    indices in key order) and ``bucket_start`` (buckets + 1 entries)."""

    def __init__(self, buckets: int, capacity: int):
        self.buckets = buckets
        self.counts = cuda.device_array(buckets, np.int32)
        self.bucket_start = cuda.device_array(buckets + 1, np.int64)
        self.slot = cuda.device_array(capacity, np.int32)
        self.order = cuda.device_array(capacity, np.int32)
        self._scan = Scan()

    def sort(self, keys, unsorted_key: int = NO_KEY) -> None:
        """Sort ``keys`` (one per particle); the bucket ``unsorted_key`` keeps atomic order."""
        n = keys.shape[0]
        if self.slot.shape[0] < n:
            self.slot = cuda.device_array(n, np.int32)
            self.order = cuda.device_array(n, np.int32)
        slot, order = self.slot[:n], self.order[:n]
        fill[blocks(self.buckets), THREADS](self.counts, 0)
        _count_keys[blocks(n), THREADS](keys, self.counts, slot)
        self._scan(self.counts, self.buckets, self.bucket_start)
        _scatter[blocks(n), THREADS](keys, slot, self.bucket_start, order)
        _sort_buckets[blocks(n), THREADS](keys, slot, self.bucket_start, order, unsorted_key)
