"""The MPS operators (METHOD §1): one kernel per module, gathering from a neighbour list."""

from .divergence import tensor_divergence
from .gradient import gradient
from .kernel import DIMENSIONS, KernelConstants, weight
from .laplacian import laplacian_scalar
from .number_density import number_density
from .velocity_gradient import velocity_gradient

__all__ = ["DIMENSIONS", "KernelConstants", "weight", "number_density", "gradient",
           "laplacian_scalar", "velocity_gradient",
           "tensor_divergence"]
