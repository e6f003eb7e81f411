"""A deck's LAMMPS commands in a canonical, order-free form (a test oracle, as the reader).

:func:`canonical_commands` lets two renderings of the same model be compared when only
their comments and line layout differ (e.g. the templates rewritten).
"""

from __future__ import annotations

import shlex

from granwaves.deck.reader import logical_lines


def _dump_modify_parts(words: list[str]) -> list[str]:
    """``dump_modify ID kw args kw args ...`` as one entry per keyword."""
    out, i = [], 2
    while i < len(words):
        kw = words[i]
        if kw == "format":
            out.append(" ".join(words[:2] + words[i:]))
            break
        n = 2 if kw == "colname" else 1
        out.append(" ".join(words[:2] + words[i : i + 1 + n]))
        i += 1 + n
    return out


def _canonical(command: str, where: str = "") -> list[str]:
    words = command.split()
    if words and words[0] == "dump_modify":
        return [where + part for part in _dump_modify_parts(words)]
    return [where + " ".join(words)]


def canonical_commands(text: str) -> list[str]:
    """The deck's LAMMPS commands, order-free: comments and ``&`` joins removed, white
    space collapsed, each command of an ``if`` (with its condition and branch) and each
    keyword of a ``dump_modify`` one entry; sorted. Two decks with the same list ask
    LAMMPS to do the same thing (commands whose order matters - fixes, computes - keep
    their relative order in both granwaves recipes; the trajectory hashes check that)."""
    out: list[str] = []
    for line in logical_lines(text):
        if line.startswith("if "):
            tokens = shlex.split(line, posix=True)
            cond, branch = tokens[1], "then"
            for tok in tokens[3:]:
                if tok == "else":
                    branch = "else"
                    continue
                out += _canonical(tok, f"if {' '.join(cond.split())} {branch}: ")
        else:
            out += _canonical(line)
    return sorted(out)
