"""Access to the LAMMPS input templates in ``lammps_templates/``, the LIGGGHTS ones in
``liggghts_templates/`` (and ``workflows/``).

In an installed wheel they live in ``granwaves/lammps_templates`` and
``granwaves/workflows`` (the build copies the top-level folders there); in an
editable checkout they are read from the top-level folders themselves.
"""

from __future__ import annotations

import string
from importlib import resources
from pathlib import Path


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
    """Text of template ``name`` (e.g. ``"tube.lmp"``)."""
    return (template_dir() / name).read_text()


def render(name: str, values: dict[str, object]) -> str:
    """Fill template ``name``; every placeholder must be given (KeyError otherwise)."""
    return DeckTemplate(read_template(name)).substitute({k: str(v) for k, v in values.items()})
