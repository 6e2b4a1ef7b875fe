"""Open boundaries: the inflow (inlet particles released into the flow) and the outflow."""

from .inflow import Hydrograph, Inflow
from .outflow import Outflow

__all__ = ["Hydrograph", "Inflow", "Outflow"]
