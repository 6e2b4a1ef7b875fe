"""Constitutive laws, one file each, behind the interface in ``base``."""

from .base import Neighbourhood, Rheology
from .newtonian import Newtonian
from .tsubaki import Tsubaki, TsubakiParameters

__all__ = ["Neighbourhood", "Rheology", "Newtonian", "Tsubaki", "TsubakiParameters"]
