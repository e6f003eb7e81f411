"""LAMMPS checkpoints: restart files written between two runs of the deck
(``write_restart ... noinit``), the forces of the checkpoint step saved beside them, and
the resume from both (lammps_templates/checkpoint.lmp; :mod:`granwaves.checkpoint` holds
the files' bookkeeping; docs/checkpoints.md).

Why the forces: velocity Verlet's first half-kick of step n+1 uses the forces of step n,
computed with the half-step velocities v(n - 1/2) (the damping is velocity dependent). A
restart file holds x(n) and v(n), not f(n). The pair history (fix NEIGH_HISTORY, copied
to the atoms at the end of each run) and the wall history (fix wall/gran) are in it.
At a checkpoint the run makes the set-up its resume makes (:func:`settle`: ``run 0 pre
yes``, neighbour lists re-built from the same positions in the same atom order, no atom
sorting in granwaves' decks, then f(n) put back), so the two go on bit for bit; against a
run without checkpoints the re-built lists change the force sums' order: round-off.

This module runs in the LAMMPS worker, which never loads numpy: ctypes and ``array``.
"""

from __future__ import annotations

import re
import time
from array import array
from pathlib import Path

from granwaves.checkpoint import KEEP, output_sizes, remove_checkpoints, write_state
from granwaves.errors import RunFailed
from granwaves.templates import section

_READ_DATA = re.compile(r"^read_data\s+\$\{datafile\}\s*$", re.MULTILINE)
#: per atom in the forces file: id, f (3), torque (3)
_WORDS = 7


def restart_name(step: int) -> str:
    """The restart file LAMMPS writes at ``step`` (``restart N checkpoint.*.restart``)."""
    return f"checkpoint.{step}.restart"


def forces_name(step: int) -> str:
    return f"checkpoint.{step}.forces"


def inertia_factor(setup: str) -> float:
    """I / (m r^2) of the deck's integrator: ``nve/sphere disc`` 0.5, ``nve/sphere`` 0.4,
    0 for ``fix nve`` (no rotation)."""
    if re.search(r"^fix\s+\S+\s+\S+\s+nve/sphere\s+disc\b", setup, re.MULTILINE):
        return 0.5
    return 0.4 if re.search(r"^fix\s+\S+\s+\S+\s+nve/sphere\b", setup, re.MULTILINE) else 0.0


def resumed_setup(setup: str, resume_section: str) -> str:
    """The deck's set-up with ``read_data ${datafile}`` replaced by ``resume_section``
    (``read_restart FILE``): every other command (contact, walls, fixes, bins, dump) is
    given again, as a restart file keeps none of the regions, computes and outputs."""
    if len(_READ_DATA.findall(setup)) != 1:
        raise RunFailed("deck.lmp has no single 'read_data ${datafile}' line to resume from")
    return _READ_DATA.sub(lambda _: resume_section, setup)


def save_forces(lmp, path: Path) -> None:
    """Atom ids, forces and torques of every atom now, as doubles (written atomically)."""
    n = int(lmp.extract_global("nlocal"))
    ids, f, t = lmp.extract_atom("id"), lmp.extract_atom("f"), lmp.extract_atom("torque")
    values = array("d")
    for i in range(n):
        values.extend((float(ids[i]), f[i][0], f[i][1], f[i][2], t[i][0], t[i][1], t[i][2]))
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        values.tofile(fh)
    tmp.replace(path)


def saved_forces(lmp, path: Path) -> list[tuple[int, tuple[float, ...]]]:
    """(local index, (fx, fy, fz, tx, ty, tz)) of every atom in the forces file ``path``."""
    values = array("d")
    with open(path, "rb") as fh:
        values.frombytes(fh.read())
    n = int(lmp.extract_global("nlocal"))
    if len(values) != _WORDS * n:
        raise RunFailed(f"{path.name} holds {len(values) // _WORDS} atoms, LAMMPS has {n}")
    ids = lmp.extract_atom("id")
    index = {int(ids[i]): i for i in range(n)}
    out = []
    for k in range(0, len(values), _WORDS):
        i = index.get(int(values[k]))
        if i is None:
            raise RunFailed(f"{path.name} names atom {int(values[k])}, which LAMMPS lacks")
        out.append((i, tuple(values[k + 1 : k + _WORDS])))
    return out


def settle(session, forces: Path, inertia: float) -> None:
    """The set-up at a checkpoint step that the run and its resume both make, so that they
    go on alike: ``run 0 pre yes post no`` (atoms remapped into the box, neighbour lists
    built from the positions now), then the saved forces and torques put back.

    During the set-up's force computation the velocities are the half-step ones,
    v(n) - dt/2 f(n)/m and omega(n) - dt/2 tau(n)/I (``inertia``: I / (m r^2), 0.4 for
    spheres, 0.5 for discs, 0 without rotation), as in the step that made f(n): LAMMPS
    rescales the tangential history of a sliding contact to the Coulomb limit even in a
    set-up (where it does not add the step's displacement), and with the full-step
    velocities that rescaling would change the spring (a measured 0.02 dyn on one sliding
    pair of the frictional tube). The velocities are put back after, bit for bit."""
    lmp = session.lmp
    saved = saved_forces(lmp, forces)
    dtf = 0.5 * float(lmp.extract_global("dt"))  # fix nve's dtf (units cgs: ftm2v = 1)
    v, w = lmp.extract_atom("v"), lmp.extract_atom("omega")
    m, r = lmp.extract_atom("rmass"), lmp.extract_atom("radius")
    kept = []
    for i, (fx, fy, fz, tx, ty, tz) in saved:
        kept.append((v[i][0], v[i][1], v[i][2], w[i][0], w[i][1], w[i][2]))
        a = dtf / m[i]
        v[i][0], v[i][1], v[i][2] = v[i][0] - a * fx, v[i][1] - a * fy, v[i][2] - a * fz
        if inertia > 0:  # rotation off (fix nve): omega stays 0, as in the run
            b = dtf / (inertia * m[i] * r[i] * r[i])
            w[i][0], w[i][1], w[i][2] = w[i][0] - b * tx, w[i][1] - b * ty, w[i][2] - b * tz
    session.command("run 0 pre yes post no")
    f, t = lmp.extract_atom("f"), lmp.extract_atom("torque")
    v, w = lmp.extract_atom("v"), lmp.extract_atom("omega")
    for (i, (fx, fy, fz, tx, ty, tz)), (vx, vy, vz, wx, wy, wz) in zip(saved, kept, strict=True):
        f[i][0], f[i][1], f[i][2], t[i][0], t[i][1], t[i][2] = fx, fy, fz, tx, ty, tz
        v[i][0], v[i][1], v[i][2], w[i][0], w[i][1], w[i][2] = vx, vy, vz, wx, wy, wz


def write_checkpoint(session, wall_s: float, inertia: float) -> None:
    """After a chunk that ended on a checkpoint step: the restart file (written under a
    temporary name, then renamed), the forces beside it, the set-up a resume makes too
    (:func:`settle`), then ``checkpoint.json``; older checkpoints are removed."""
    step, directory = session.step, session.directory
    restart = directory / restart_name(step)
    tmp = directory / f".{restart.name}.tmp"
    session.command(section("checkpoint.lmp", "write", {"step": step, "file": tmp.name}))
    tmp.replace(restart)
    save_forces(session.lmp, directory / forces_name(step))
    settle(session, directory / forces_name(step), inertia)
    files = [restart.name, forces_name(step)]
    state = {"step": step, "engine": "lammps", "files": files, "wall_s": wall_s}
    state["outputs"] = output_sizes(directory)
    state["written"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    write_state(directory, state)
    remove_checkpoints(directory, keep=(*KEEP, *files))


def resume_session(session, state: dict, inertia: float) -> None:
    """Set the system of a resumed session up with the checkpoint's forces (:func:`settle`):
    the next ``advance`` continues as the uninterrupted run did."""
    settle(session, session.directory / state["files"][1], inertia)
    session.step = int(state["step"])
    session._first = False
