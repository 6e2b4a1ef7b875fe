"""Constitutive laws, one file each, behind the interface in ``base``; ``LAWS`` registers
each by the name a case file gives (``[rheology] law = ...``)."""

from .base import Rheology
from .newtonian import Newtonian
from .tsubaki import Tsubaki, TsubakiParameters

LAWS: dict[str, type[Rheology]] = {
    "newtonian": Newtonian,
    "tsubaki": Tsubaki,
}

__all__ = ["LAWS", "Rheology", "Newtonian", "Tsubaki", "TsubakiParameters"]
