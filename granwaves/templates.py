"""Access to the LAMMPS input templates in ``lammps_templates/``, the LIGGGHTS ones in
``liggghts_templates/`` (and ``workflows/``).

A template is a commented LAMMPS input with ``@{name}`` placeholders (LAMMPS keeps
``${name}`` for its own variables). A recipe file may hold named sections: a line
``##[name]`` starts section ``name``; other lines starting with ``##`` document the
file and are never copied into a deck.

In an installed wheel the folders live in ``granwaves/lammps_templates`` and
``granwaves/workflows`` (the build copies the top-level folders there); in an
editable checkout they are read from the top-level folders themselves.
"""

from __future__ import annotations

import re
import string
from functools import cache
from importlib import resources
from pathlib import Path

_SECTION = re.compile(r"^##\[(\w+)\]\s*$")


class DeckTemplate(string.Template):
    """``@{name}`` placeholders: LAMMPS itself uses ``${name}`` for its variables."""

    delimiter = "@"


def shipped_dir(name: str) -> Path:
    """A top-level folder of the repository that the wheel ships inside the package
    (``lammps_templates``, ``workflows``): the packaged copy, else the checkout's."""
    packaged = resources.files("granwaves") / name
    if packaged.is_dir():
        return Path(str(packaged))
    checkout = Path(__file__).resolve().parent.parent / name
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError(f"{name}/ is missing from this granwaves installation")


def template_dir() -> Path:
    """The folder holding the ``*.lmp`` templates."""
    return shipped_dir("lammps_templates")


def liggghts_template_dir() -> Path:
    """The folder holding the LIGGGHTS ``*.lmp`` templates (granwaves.liggghts.deck)."""
    return shipped_dir("liggghts_templates")


def read_template(name: str) -> str:
    """Text of template ``name`` (e.g. ``"flow.lmp"``)."""
    return (template_dir() / name).read_text()


@cache
def sections(name: str) -> dict[str, str]:
    """The named sections of template ``name`` (``""``: the text before the first
    ``##[...]`` marker), each without its ``##`` documentation lines."""
    out: dict[str, list[str]] = {"": []}
    current = ""
    for line in read_template(name).splitlines(keepends=True):
        m = _SECTION.match(line)
        if m:
            current = m.group(1)
            out[current] = []
        elif not line.startswith("##"):
            out[current].append(line)
    return {k: "".join(v) for k, v in out.items()}


def fill(text: str, values: dict[str, object] | None = None) -> str:
    """``text`` with every ``@{name}`` replaced (KeyError for a missing value)."""
    return DeckTemplate(text).substitute({k: str(v) for k, v in (values or {}).items()})


def section(name: str, part: str, values: dict[str, object] | None = None) -> str:
    """Section ``part`` of template ``name`` filled with ``values``, final newline removed."""
    return fill(sections(name)[part], values).rstrip("\n")


def render(name: str, values: dict[str, object]) -> str:
    """Fill template ``name`` (its text before any section); every placeholder must be given."""
    return fill(sections(name)[""], values)
