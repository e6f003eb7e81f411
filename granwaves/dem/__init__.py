"""Pure-numpy reference DEM computing the same model as the LAMMPS deck.

The model is the paper's contact law (eqs. ``eq:fnormal``, ``eq:fshear``) as
mapped onto LAMMPS by :mod:`granwaves.contact`: ``pair_style granular`` with
``hertz`` + ``damping mass_velocity`` + ``tangential linear_nohistory`` (mu = 0)
or ``linear_history`` (mu > 0), ``fix wall/gran`` / ``fix wall/gran/region`` for
straight walls, ``fix nve`` (no rotation), ``fix gravity`` along -y,
``fix enforce2d``. Every kernel says which LAMMPS function it mirrors, so that
the two engines agree number for number (to rounding).

Modules: :mod:`.state` (particle arrays), :mod:`.walls` (straight walls),
:mod:`.neighbors` (Verlet list on a cell grid), :mod:`.forces` (contact
kernels and history), :mod:`.integrators` (velocity Verlet as ``fix nve``, the
paper's fifth-order Gear predictor-corrector), :mod:`.simulation`
(:class:`ReferenceDEM`), :mod:`.reference` (independent closed forms and ODE
integrations used to validate the DEM), :mod:`.scenarios` (collisions, a disc on a
floor, the paper's tube, with the paper's coefficients).
"""

from granwaves.dem.simulation import ReferenceDEM
from granwaves.dem.state import ParticleState
from granwaves.dem.walls import StraightWall, hopper_walls, tube_walls

__all__ = [
    "ParticleState",
    "ReferenceDEM",
    "StraightWall",
    "hopper_walls",
    "tube_walls",
]
