"""From a validated case to a ``CudaExplicitMPS``."""

from __future__ import annotations

from ..case import Case
from ..run import build_stepper
from .device import require_device
from .stepper import CudaExplicitMPS


def build_cuda_stepper(case: Case) -> CudaExplicitMPS:
    """The CUDA counterpart of ``run.build_stepper``: the same state, law, model and limits
    (taken from the CPU stepper that ``build_stepper`` makes), stepped on the device."""
    require_device()
    if getattr(case.numerics, "backend", "cpu") != "cpu":  # build_stepper would come back here
        case = case.model_copy(update={
            "numerics": case.numerics.model_copy(update={"backend": "cpu"})})
    return CudaExplicitMPS.from_stepper(build_stepper(case))
