"""The base of every section of a case file (``case.py``; a law's settings live in its file)."""

import json
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Section(BaseModel):
    # NaN and infinity are refused everywhere: no physical input of a case is either.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


Positive = Annotated[float, Field(gt=0)]


def validate_strictly(model: type[BaseModel], table: dict) -> BaseModel:
    """``table`` (read from TOML, or a command line) validated into ``model`` with no type
    converted into another: a boolean is not a number, a number is not a boolean, a string
    is neither, and a count is a whole number (3, not 3.0). An integer is a number wherever a
    real one is asked for, and an array fills a tuple, as in JSON, whose strict mode this is
    (values JSON cannot hold, such as TOML dates, arrive as strings and are refused)."""
    return model.model_validate_json(json.dumps(table, default=str), strict=True)
