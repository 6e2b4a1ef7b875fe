"""The base of every section of a case file (``case.py``; a law's settings live in its file)."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Section(BaseModel):
    # NaN and infinity are refused everywhere: no physical input of a case is either.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


Positive = Annotated[float, Field(gt=0)]
