"""The example cases shipped inside the package: list them, copy them out, run one by name.

Each example is ``examples/NAME.toml``; its one-line description is its ``[case] description``,
so it is written once, in the file itself. Data files an example needs (the keys of
``case.FILE_KEYS``, such as a hydrograph CSV) lie beside it and travel with it.
"""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

from .case import CaseError, file_values

EXAMPLES_DIR = Path(__file__).with_name("examples")


def example_names() -> list[str]:
    return sorted(p.stem for p in EXAMPLES_DIR.glob("*.toml"))


def _raw(name: str) -> dict:
    return tomllib.loads((EXAMPLES_DIR / f"{name}.toml").read_text(encoding="utf-8"))


def description(name: str) -> str:
    return _raw(name).get("case", {}).get("description", "")


def data_files(name: str) -> list[str]:
    """The data files of an example, as written in it: paths relative to the case file."""
    return [holder[key] for _, holder, key in file_values(_raw(name))]


def _unknown(names: list[str]) -> CaseError:
    listed = ", ".join(example_names())
    which = "example" if len(names) == 1 else "examples"
    return CaseError(f"no shipped {which} called {', '.join(map(repr, names))}; the examples "
                     f"are: {listed} (debrismps examples describes them)")


def example_file(name: str) -> Path | None:
    """The case file of the example ``name`` (``NAME`` or ``NAME.toml``), or None."""
    stem = name.removesuffix(".toml")
    return EXAMPLES_DIR / f"{stem}.toml" if stem in example_names() else None


def locate_case(text: str) -> tuple[Path, str | None]:
    """The case file ``text`` names on the command line, and a note saying which one it is
    when the name could mean a shipped example: a file that exists wins over an example."""
    path = Path(text)
    example = example_file(text) if path.name == text else None
    if path.is_file():
        note = (f"using the case file {text!r} here, not the shipped example of that name"
                if example else None)
        return path, note
    if example is not None:
        return example, f"using the shipped example {example.stem!r} ({example})"
    if path.name == text and path.suffix in ("", ".toml"):
        raise CaseError(f"case file {text!r} does not exist, and {_unknown([text])}")
    raise CaseError(f"case file {text!r} does not exist or is not a file")


def copy_examples(names: list[str], destination: Path, force: bool = False) -> list[Path]:
    """Write the examples ``names`` and their data files into ``destination``; returns the
    files written. An existing file is kept unless ``force``."""
    unknown = [n for n in names if example_file(n) is None]
    if unknown:
        raise _unknown(unknown)
    stems = list(dict.fromkeys(n.removesuffix(".toml") for n in names))
    files = [rel for stem in stems for rel in (f"{stem}.toml", *data_files(stem))]
    destination = Path(destination)
    if destination.exists() and not destination.is_dir():
        raise CaseError(f"--to {str(destination)!r} exists and is not a directory")
    present = [rel for rel in files if (destination / rel).exists()]
    if present and not force:
        raise CaseError(f"{', '.join(present)} already in {str(destination)!r}; pass --force "
                        f"to overwrite")
    written = []
    try:
        for rel in files:
            target = destination / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(EXAMPLES_DIR / rel, target)
            written.append(target)
    except OSError as error:
        raise CaseError(f"--to {str(destination)!r}: cannot write {error.filename}: "
                        f"{error.strerror}") from None
    return written
