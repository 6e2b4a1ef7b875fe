"""A sweep's design expanded into its members, each a set of case values.

A member is named by a hash of the case table it runs (the base case file with ``[set]`` and
its own values applied, before validation) and of the content of the data files it names, so
the same values give the same member whatever design lists them: adding values to a grid
reuses the runs already made, and changing the base case, ``[set]`` or a data file (a
hydrograph) makes new members instead of reusing stale ones.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scipy.stats import qmc

from ..case import data_files, read_case_table
from .spec import Range, Sweep

ID_LENGTH = 12  # hex digits of the hash: collisions are negligible for any real sweep


@dataclass(frozen=True)
class Member:
    id: str
    values: dict[str, Any]  # the design's values (the parameters it changes)
    overrides: dict[str, Any]  # everything set on the base case: [set], then the values


def design_values(sweep: Sweep) -> list[dict[str, Any]]:
    """The values of every member, in the design's order."""
    if sweep.design == "members":
        return [dict(m) for m in sweep.members]
    names = list(sweep.parameters)
    if sweep.design == "grid":
        return [dict(zip(names, combination))
                for combination in itertools.product(*sweep.parameters.values())]
    if sweep.design == "one-at-a-time":
        return [{}] + [{name: value} for name in names for value in sweep.parameters[name]]
    return latin_hypercube(sweep.parameters, sweep.samples, sweep.seed)


def latin_hypercube(parameters: dict[str, list | Range], samples: int,
                    seed: int) -> list[dict[str, Any]]:
    """``samples`` members, one per stratum of every parameter (scipy's LatinHypercube with
    ``seed``): a range is sampled uniformly (or in its log), a list picks its entries."""
    unit = qmc.LatinHypercube(d=len(parameters), rng=seed).random(samples)
    members = []
    for row in unit:
        member = {}
        for (name, spec), u in zip(parameters.items(), row):
            if isinstance(spec, Range):
                if spec.log:
                    low, high = math.log(spec.min), math.log(spec.max)
                    member[name] = math.exp(low + u * (high - low))
                else:
                    member[name] = spec.min + u * (spec.max - spec.min)
            else:
                member[name] = spec[min(int(u * len(spec)), len(spec) - 1)]
        members.append(member)
    return members


def expand(sweep: Sweep, base: Path) -> list[Member]:
    """The members of the sweep, duplicates (the same case twice) listed once."""
    members: dict[str, Member] = {}
    for values in design_values(sweep):
        overrides = {**sweep.set, **values}
        member_id = case_hash(read_case_table(base, overrides))
        members.setdefault(member_id, Member(member_id, values, overrides))
    return list(members.values())


def case_hash(table: dict) -> str:
    digests = {key: file["sha256"] for key, file in data_files(table).items()}
    # A case without data files keeps the id it had before they were hashed.
    identity = {**table, "data_files": digests} if digests else table
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:ID_LENGTH]
