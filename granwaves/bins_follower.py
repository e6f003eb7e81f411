"""Read the in-run bins file while the engine writes it.

LAMMPS lets go of the interpreter while it integrates, so a thread can parse the
``fix ave/chunk`` samples written so far on the second core; at the end of the run
only the last ones are left. :meth:`BinsFollower.finish` returns exactly what
:func:`granwaves.binsfile.read_chunk_file` would parse from the whole file with its
fast reader (the pieces are whole samples, each read by
:func:`granwaves.binsfile.regular_chunks`, and checked to agree with each other), or
None — a file the fast reader would refuse, or one that was replaced or rewritten
while it was followed — and then the whole file is read as before, by the careful
reader where needed, which names the damage.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np

from granwaves.binsfile import is_sample_line, regular_chunks


class BinsFollower:
    """Parse a growing ``bins.chunk`` in a thread (:meth:`start`), then :meth:`finish`."""

    def __init__(self, path: str | Path, poll_s: float = 0.1) -> None:
        self.path, self.poll_s = Path(path), poll_s
        self._file = None
        self._pending = b""
        self._steps: list[int] = []
        self._blocks: list[np.ndarray] = []
        self._header: str | None = None  # the nbins word of the first sample's header
        self._broken = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> BinsFollower:
        self._thread = threading.Thread(target=self._follow, name="granwaves-bins", daemon=True)
        self._thread.start()
        return self

    def finish(self) -> tuple[list[int], np.ndarray] | None:
        """The whole file's (steps, data), as the fast reader gives them; None if not."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        unchanged = False
        try:
            self._read_more()
            tail = self._pending.decode()
            if _body_lines(tail):
                self._parse(tail)  # what is left must be whole samples, ending in a newline
            elif tail and not tail.endswith("\n"):
                self._broken = True
            unchanged = self._same_file()
        except (OSError, UnicodeDecodeError):
            self._broken = True
        finally:
            if self._file is not None:
                self._file.close()
        if self._broken or not self._blocks or not unchanged:
            return None
        return self._steps, np.concatenate(self._blocks)

    # ---- the thread ------------------------------------------------------------------
    def _follow(self) -> None:
        while not self._stop.wait(self.poll_s) and not self._broken:
            try:
                self._read_more()
                self._parse_whole_samples()
            except (OSError, UnicodeDecodeError):
                self._broken = True

    def _read_more(self) -> None:
        if self._file is None:
            try:
                self._file = open(self.path, "rb")  # noqa: SIM115 (closed by finish)
            except FileNotFoundError:
                return
        self._pending += self._file.read()

    def _parse_whole_samples(self) -> None:
        """Parse the pending text up to the end of its last complete sample."""
        end = self._pending.rfind(b"\n") + 1
        if end == 0 or self._broken:
            return
        text = self._pending[:end].decode()  # a newline never sits inside a UTF-8 character
        lines = text.split("\n")[:-1]
        body = [i for i, ln in enumerate(lines) if is_sample_line(ln)]
        if not body:
            return
        head = lines[body[0]].split()
        if len(head) != 3 or not head[1].isdigit() or int(head[1]) < 1:
            self._broken = True
            return
        per_sample = int(head[1]) + 1
        whole = len(body) // per_sample * per_sample
        if whole == 0:
            return
        cut = sum(len(ln) + 1 for ln in lines[: body[whole - 1] + 1])
        self._parse(text[:cut])
        self._pending = self._pending[len(text[:cut].encode()) :]

    def _parse(self, text: str) -> None:
        """Whole samples ``text``: read them, or mark the file as one for the full read."""
        parsed = regular_chunks(text)
        if parsed is None:
            self._broken = True
            return
        steps, data = parsed
        word = _body_lines(text)[0].split()[1]
        if self._header is None:
            self._header = word
        elif word != self._header or data.shape[2] != self._blocks[0].shape[2]:
            self._broken = True
            return
        self._steps += steps
        self._blocks.append(data)

    def _same_file(self) -> bool:
        """The path still names the file followed, and it holds no more than was read."""
        if self._file is None:
            return False
        now = os.stat(self.path)
        mine = os.fstat(self._file.fileno())
        return (now.st_ino, now.st_dev) == (
            mine.st_ino,
            mine.st_dev,
        ) and now.st_size == self._file.tell()


def _body_lines(text: str) -> list[str]:
    return [ln for ln in text.split("\n") if is_sample_line(ln)]
