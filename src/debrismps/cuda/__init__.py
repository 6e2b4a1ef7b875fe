"""GPU backend: the explicit MPS step on an NVIDIA GPU through numba.cuda (docs/gpu.md).

``build_cuda_stepper(case)`` is the CUDA counterpart of ``run.build_stepper``; the stepper it
returns works with ``Simulation`` and the output writers as the CPU one does.
``device_status()`` says whether a GPU (or the CUDA simulator) can be used here.
"""

from .build import build_cuda_stepper
from .device import CudaUnavailable, device_status
from .stepper import CudaExplicitMPS

__all__ = ["CudaExplicitMPS", "CudaUnavailable", "build_cuda_stepper", "device_status"]
