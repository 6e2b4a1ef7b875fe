"""Open boundaries: the inflow (inlet particles released into the flow) and the outflow."""

from .hydrograph import Hydrograph
from .inflow import Inflow
from .open_edges import OpenEdges
from .outflow import Outflow

__all__ = ["Hydrograph", "Inflow", "OpenEdges", "Outflow"]
