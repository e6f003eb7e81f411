"""The ``granwaves`` command line.

Each sub-command lives in :mod:`granwaves.commands.<name>` and provides
``add_arguments(parser)`` and ``run(args) -> int``. Only the chosen command's
module is imported, so start-up stays cheap (no numpy/LAMMPS for ``--help``).

Exit codes (docs/design.md): 0 success, 2 bad input (one paragraph on stderr, no
traceback), 1 a run that failed (with the engine's own message).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys
import warnings

from granwaves import __version__
from granwaves.errors import InputError, RunFailed

#: command name -> one-line help; the module is granwaves.commands.<name>
COMMANDS: dict[str, str] = {
    "run": "run one simulation from a scenario file",
    "plot": "draw the space-time density and velocity diagrams of a run directory",
    "deck": "write a self-contained LAMMPS bundle (no Python needed to run it)",
    "analyze": "wave speeds, flux-density curve and figures of a run directory",
    "waves": "wave-speed extraction on a fields.npz file",
    "sweep": "run a batch of scenarios and build one results table",
    "calibrate": "infer unstated parameters: chi2 of measured targets over a sweep",
    "theory": "the paper's 1-D continuum equations, dispersion relations, tube/hopper formulas",
    "validate": "cross-check LAMMPS against the reference numpy DEM",
    "report": "reproduce the paper's figures and tables, with a verdict for each",
    "export": "a run's particles and walls as VTK files for ParaView/OVITO (--vtk)",
}


def _top_parser() -> argparse.ArgumentParser:
    epilog = "commands:\n" + "\n".join(f"  {n:<10} {h}" for n, h in COMMANDS.items())
    p = argparse.ArgumentParser(
        prog="granwaves",
        description="Density waves in granular flows (after J. Lee).",
        epilog=epilog + "\n\nRun 'granwaves COMMAND --help' for a command's options.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="store_true", help="print the version and exit")
    p.add_argument("command", nargs="?", help=argparse.SUPPRESS)
    return p


class _Parser(argparse.ArgumentParser):
    """argparse that exits with code 2 and one line, as docs/design.md asks."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised via CLI tests
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        _top_parser().print_help()
        return 0 if argv else 2
    if argv[0] == "--version":
        print(f"granwaves {__version__}")
        return 0
    name, rest = argv[0], argv[1:]
    _one_blas_thread()
    if name not in COMMANDS:
        sys.stderr.write(
            f"granwaves: unknown command {name!r}; choose one of: {', '.join(COMMANDS)}\n"
        )
        return 2
    module = importlib.import_module(f"granwaves.commands.{name}")
    if hasattr(module, "warm_up"):  # e.g. run: the LAMMPS worker starts before numpy loads
        module.warm_up()
    parser = _Parser(prog=f"granwaves {name}", description=COMMANDS[name])
    module.add_arguments(parser)
    args = parser.parse_args(rest)
    _terminate_as_interrupt()
    _quiet_library_warnings()
    try:
        return int(module.run(args) or 0)
    except InputError as exc:
        sys.stderr.write(f"granwaves {name}: error: {exc}\n")
        return 2
    except RunFailed as exc:
        sys.stderr.write(f"granwaves {name}: run failed: {exc}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write(f"granwaves {name}: interrupted\n")
        return 130
    except BrokenPipeError:
        return _closed_stdout()
    except OSError as exc:  # an output that cannot be written (read-only, full, not a dir)
        sys.stderr.write(f"granwaves {name}: error: {_os_error_line(exc)}\n")
        return 2


def console() -> None:
    """The ``granwaves`` executable: :func:`main`, then the exit.

    All output is written and closed by then; ``gc.freeze()`` spares the interpreter's
    collections at shut-down from walking every object of numpy, LAMMPS's wrapper and
    the run's arrays once more (25 ms of a default run's 40 ms exit).
    """

    code = main()
    gc.freeze()
    sys.exit(code)


def _one_blas_thread() -> None:
    """One OpenBLAS thread unless the user chose otherwise (before numpy is imported).

    A command's linear algebra is small, and the simulation runs on its own cores;
    OpenBLAS's default pool (one spinning thread per core) costs about 40 ms at import
    and competes with LAMMPS and with the other points of a parallel sweep.
    """

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _quiet_library_warnings() -> None:
    """matplotlib's and MDAnalysis' UserWarnings are not for the user of a command."""

    for module in ("matplotlib", "MDAnalysis"):
        warnings.filterwarnings("ignore", category=UserWarning, module=module)


def _terminate_as_interrupt() -> None:
    """SIGTERM (``kill``, SLURM's time limit) and SIGHUP (a closed terminal or ssh
    session) end a command like Ctrl-C: a started run is recorded ``failed``
    ("interrupted"), a sweep's table is rewritten; exit 130."""
    # lazy: signal +0.5 ms at import (bench_imports.py)
    import signal

    def interrupt(signum, frame) -> None:
        signal.signal(signum, signal.SIG_DFL)  # a second one ends at once
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) == signal.SIG_DFL:
            signal.signal(sig, interrupt)


def _os_error_line(exc: OSError) -> str:
    """``cannot write PATH: REASON`` for an OSError (the path, not a traceback)."""
    where = exc.filename if exc.filename is not None else "an output file"
    reason = exc.strerror or str(exc)
    if exc.filename2 is not None:
        where = f"{where} -> {exc.filename2}"
    return f"cannot write {where}: {reason}"


def _closed_stdout() -> int:
    """The reader of stdout went away (``granwaves waves --json | head``): exit quietly."""

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())  # no second BrokenPipe when Python flushes
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
