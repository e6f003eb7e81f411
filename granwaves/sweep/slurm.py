"""The SLURM executor: one job array, a task per run, then the same results table.

Each array task runs ``python -m granwaves sweep --task DIR --index $SLURM_ARRAY_TASK_ID``,
which runs one point exactly like the local executor does (same lock, same
skip-if-finished rule), so a re-submitted array does no run twice.
"""

from __future__ import annotations

import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

from granwaves.errors import InputError, RunFailed
from granwaves.rundir import atomic_write_text, read_json_object
from granwaves.sweep.results import is_finished

SCRIPT_NAME = "array.sbatch"


def check_reachable(timeout: float = 15.0) -> None:
    """Exit-2 error unless ``sbatch`` exists and the controller answers ``sinfo``."""
    for tool in ("sbatch", "squeue", "sinfo"):
        if shutil.which(tool) is None:
            raise InputError(f"SLURM is not reachable: {tool} is not on PATH")
    try:
        proc = subprocess.run(
            ["sinfo", "-h", "-o", "%P %a"], capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        raise InputError(f"SLURM is not reachable: sinfo did not answer in {timeout:g} s") from None
    if proc.returncode != 0:
        msg = (proc.stderr or proc.stdout).strip().splitlines()
        raise InputError(f"SLURM is not reachable: sinfo failed: {msg[-1] if msg else '?'}")


def array_script(
    sweep_dir: Path, n: int, engine: str, sbatch_lines: list[str], array_limit: int | None = None
) -> str:
    """The job array's script; ``array_limit``: at most that many tasks at once (``%N``)."""
    python = shlex.quote(sys.executable)
    limit = f"%{array_limit}" if array_limit else ""
    lines = [
        "#!/bin/bash",
        "#SBATCH --job-name=granwaves",
        f"#SBATCH --array=0-{n - 1}{limit}",
        "#SBATCH --ntasks=1",
        "#SBATCH --cpus-per-task=1",
        f"#SBATCH --output={sweep_dir}/slurm/%A_%a.out",
        *[f"#SBATCH {line}" for line in sbatch_lines],
        "# one granwaves sweep point per array task (same rules as the local executor)",
        f"exec {python} -m granwaves sweep --task {shlex.quote(str(sweep_dir))} "
        f"--index $SLURM_ARRAY_TASK_ID --engine {engine}",
    ]
    return "\n".join(lines) + "\n"


def submit(
    sweep_dir: Path, n: int, engine: str, sbatch_args: list[str], array_limit: int | None = None
) -> str:
    """Write the array script and submit it; return the job id."""
    (sweep_dir / "slurm").mkdir(parents=True, exist_ok=True)
    script = sweep_dir / "slurm" / SCRIPT_NAME
    atomic_write_text(script, array_script(sweep_dir, n, engine, [], array_limit))
    proc = subprocess.run(
        ["sbatch", "--parsable", *sbatch_args, str(script)], capture_output=True, text=True
    )
    if proc.returncode != 0:
        raise RunFailed(f"sbatch failed: {proc.stderr.strip()}")
    job_id = proc.stdout.strip().split(";")[0]
    atomic_write_text(sweep_dir / "slurm" / "job_id", job_id + "\n")
    return job_id


#: the first pause between two ``squeue`` polls (s), its growth factor and its cap
POLL_FIRST_S, POLL_GROWTH, POLL_MAX_S = 1.0, 1.5, 30.0


def poll_intervals(
    first_s: float = POLL_FIRST_S, growth: float = POLL_GROWTH, cap: float = POLL_MAX_S
):
    """1, 1.5, 2.25, ... s, up to ``cap``: a long array is not polled every second."""
    pause = first_s
    while True:
        yield pause
        pause = min(cap, pause * growth)


def wait(
    job_id: str,
    poll_s: float = POLL_FIRST_S,
    timeout_s: float | None = None,
    on_poll=None,
    max_poll_s: float = POLL_MAX_S,
) -> None:
    """Block until no task of ``job_id`` is pending or running, polling ``squeue`` with
    a growing pause (:func:`poll_intervals`); RunFailed after ``timeout_s`` (the array
    goes on: ``granwaves sweep --collect DIR`` later)."""
    t0 = time.monotonic()
    for pause in poll_intervals(poll_s, POLL_GROWTH, max_poll_s):
        proc = subprocess.run(
            ["squeue", "-h", "-j", job_id, "-o", "%i %t"], capture_output=True, text=True
        )
        active = [ln for ln in proc.stdout.splitlines() if ln.strip()]
        if proc.returncode == 0 and not active:
            return
        if on_poll:
            on_poll(len(active))
        left = None if timeout_s is None else timeout_s - (time.monotonic() - t0)
        if left is not None and left <= 0:
            raise RunFailed(
                f"SLURM job {job_id} still running after {timeout_s:g} s; it goes on: "
                "collect its results later with granwaves sweep --collect DIR"
            )
        time.sleep(pause if left is None else max(0.0, min(pause, left)))


class ManifestProgress:
    """Progress of a SLURM array from the run manifests: ``on_done(row)`` once for each
    point whose manifest turned ``ok`` or ``failed`` since the submission (a point
    already finished and intact is reported at once, as its task will skip it)."""

    def __init__(self, sweep_dir: Path, points, on_done) -> None:

        self.sweep_dir, self.on_done = Path(sweep_dir), on_done
        self.pending: dict[str, float | None] = {}  # run id -> manifest mtime at submission
        self.finished: list[str] = []  # reported during the array (their task may still
        # have been writing analysis.json: the caller rebuilds these rows at the end)
        for p in points:
            status, mtime = self._state(p.run_id)
            if status == "ok" and is_finished(self.sweep_dir / "runs" / p.run_id, p):
                on_done({"run_id": p.run_id, "status": status, "skipped": True})
            else:
                self.pending[p.run_id] = mtime

    def _state(self, run_id: str) -> tuple[str | None, float | None]:
        path = self.sweep_dir / "runs" / run_id / "manifest.json"
        try:
            mtime = path.stat().st_mtime_ns
        except OSError:
            return None, None
        return (read_json_object(path)[0] or {}).get("status"), mtime

    def poll(self) -> None:
        """Report the points that finished since the last poll."""
        for run_id, before in list(self.pending.items()):
            status, mtime = self._state(run_id)
            if status in ("ok", "failed") and mtime != before:
                del self.pending[run_id]
                self.finished.append(run_id)
                self.on_done({"run_id": run_id, "status": status, "skipped": False})
