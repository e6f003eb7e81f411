"""``report.md``: a summary table, then one section per figure or table of the paper."""

from __future__ import annotations

from granwaves.report.common import Section


def _cell(value) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def table(rows: list[dict]) -> str:
    if not rows:
        return ""
    cols = list(rows[0])
    for r in rows[1:]:
        cols += [c for c in r if c not in cols]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_cell(r.get(c, "")) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def render(sections: list[Section], header: dict) -> str:
    out = [
        '# granwaves report: J. Lee, "Density waves in the flows of granular media"',
        "",
        f"Made by `{header['command']}` on {header['date']} (granwaves {header['granwaves']}, "
        f"LAMMPS {header['lammps']}) in {header['minutes']:.1f} min on {header['cores']} cores "
        "(runs already present are collected, not run again; the runs themselves took "
        f"{header['run_minutes']:.1f} core-minutes of simulation); mode: **{header['mode']}**. "
        "Every run lives under `runs/`; each section names the command that made it. Two "
        "numbers *agree* when they differ by less than two combined standard errors; a "
        "contrast grows when its growth rate exceeds three. Waves are followed as *branches* "
        "through the seeds of a point, with errors *between seeds*; runs whose contacts "
        "overlap by more than a quarter diameter are *invalid* and excluded.",
        "",
        *([f"Merged: {header['merged']}.", ""] if header.get("merged") else []),
        "## Summary",
        "",
        table(
            [
                {
                    "item": s.title,
                    "paper": s.paper,
                    "ours": s.ours,
                    "verdict": f"**{s.verdict}** — {s.why}",
                }
                for s in sections
            ]
        ),
        "",
    ]
    for s in sections:
        out += [
            f"## {s.title}",
            "",
            f"*Paper:* {s.paper}",
            "",
            f"*Ours:* {s.ours}",
            "",
            f"*Verdict:* **{s.verdict}** — {s.why}",
            "",
        ]
        if s.table:
            out += [table(s.table), ""]
        for f in s.figures:
            out += [f"![{f}]({f})", ""]
        if s.command:
            out += [f"Made by: `{s.command}`", ""]
    return "\n".join(out)
