"""debrismps: 3-D explicit MPS for debris flows."""

import os

# numba's OpenMP threads spin while they wait for each other by default. On a machine where
# another busy process shares the cores, a spinning thread waits for one that is not running:
# two runs side by side on 2 cores went 2.5 times slower each than with passive waiting, which
# costs 3 % when a run has the cores to itself (docs/performance.md). Set before numba loads
# its OpenMP library; a value the user exported is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# numba starts one thread per core of the machine; a process limited to fewer cores (taskset,
# a container's CPU set) would run more threads than cores. Use the cores it may run on.
if hasattr(os, "sched_getaffinity"):
    os.environ.setdefault("NUMBA_NUM_THREADS", str(max(1, len(os.sched_getaffinity(0)))))

__version__ = "0.1.0"
