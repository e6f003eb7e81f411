"""A reader of rendered decks: the test oracle of the deck model (``parse(render(m)) == m``).

Nothing in granwaves runs from this module: both engines take the
:class:`~granwaves.deck.model.DeckModel` itself. The tests read every workflow's
rendered ``deck.lmp`` and ``particles.data`` back with LAMMPS's own rules (comments,
``&`` continuations, index and equal-style variables, ``%.15g`` substitution) and
compare what they find with the model that was rendered.
"""

from __future__ import annotations

import ast
import math
import operator
import re
import shlex
from dataclasses import dataclass, field

import numpy as np

from granwaves.deck.model import LAMMPS_MASS_KEYWORD, Bins, Box, Dump, Parking, Walls, lammps_equal
from granwaves.errors import RunFailed
from granwaves.normal_law import NORMAL_LAWS

_AVE_CHUNK_KEYWORDS = set(
    "norm ave bias adof cdof file overwrite format title1 title2 title3 discard".split()
)


# ---- radius classes: per-type coefficients --------------------------------------

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul}
_BINARY[ast.Div] = operator.truediv


def evaluate_formula(text: str) -> float:
    """An equal-style formula of numbers, ``+ - * /``, parentheses and ``sqrt()`` (the
    ``${...}`` already substituted), evaluated as ``Variable::evaluate`` does: numbers
    read exactly, ``*`` and ``/`` before ``+`` and ``-``, left to right, in doubles."""

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            return float(node.value)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -ev(node.operand)
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "sqrt"
            and len(node.args) == 1
            and not node.keywords
        ):
            return math.sqrt(ev(node.args[0]))
        raise RunFailed(f"deck.lmp: formula {text!r} is not one the numpy engine evaluates")

    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise RunFailed(f"deck.lmp: cannot read the formula {text!r}") from None
    return ev(tree.body)


@dataclass(frozen=True)
class TypeCoefficients:
    """The deck's per-type Hertz k_N (radius classes) as LAMMPS uses them (type - 1 indexed):
    ``pair_k_N`` (K, K) from ``pair_coeff a b``, ``wall_k_N`` (K,) from the class wall fixes."""

    pair_k_N: np.ndarray
    wall_k_N: np.ndarray


def _coefficient(word: str, formulas: dict[str, str], variables: dict[str, str]) -> float:
    """The number LAMMPS reads for a pair_coeff / fix word: ``${v}`` of an equal-style
    variable (substituted with %.15g), of an index variable (its text), or a number."""
    m = re.fullmatch(r"\$\{(\w+)\}", word)
    if m is None:
        return float(word)
    name = m.group(1)
    if name in formulas:
        return lammps_equal(evaluate_formula(_subst(formulas[name], variables)))
    if name in variables:
        return float(variables[name])
    raise RunFailed(f"deck.lmp: ${{{name}}} is not defined")


def deck_type_coefficients(text: str) -> TypeCoefficients | None:
    """Per-type k_N of a radius-classes deck, read from its text; None for ``pair_coeff * *``.

    Only k_N may differ between the pair_coeff lines, and between the wall fixes (the
    other words are those of the single mapping, ``deck.pair`` / ``deck.wall``, which
    the DEM uses for all types); a deck with more differences is refused.
    """
    lines = logical_lines(text)
    variables = deck_variables(lines)
    formulas = {}
    for ln in lines:
        m = re.match(r"^variable\s+(\S+)\s+equal\s+(.+)$", ln)
        if m:
            formulas[m.group(1)] = m.group(2)
    coeffs = [ln.split() for ln in lines if re.match(r"^pair_coeff\s", ln)]
    if all(c[1:3] == ["*", "*"] for c in coeffs):
        return None
    words = {law.lammps_word for law in NORMAL_LAWS.values()}
    if any("*" in c[1] or "*" in c[2] or c[3] not in words for c in coeffs):
        raise RunFailed(f"deck.lmp: expected 'pair_coeff a b <{'|'.join(sorted(words))}> k_N ...'")
    if len({tuple(c[5:]) for c in coeffs}) != 1:
        raise RunFailed("deck.lmp: pair_coeff lines that differ in more than k_N")
    k = max(max(int(c[1]), int(c[2])) for c in coeffs)
    pair = np.full((k, k), np.nan)
    for c in coeffs:
        a, b = int(c[1]) - 1, int(c[2]) - 1
        pair[a, b] = pair[b, a] = _coefficient(c[4], formulas, variables)
    groups = {}
    for ln in lines:
        m = re.match(r"^group\s+(\S+)\s+type\s+(\d+)\s*$", ln)
        if m:
            groups[m.group(1)] = int(m.group(2))
    wall = np.full(k, np.nan)
    rest = set()
    for ln in lines:
        m = re.match(
            r"^fix\s+\S+\s+(\S+)\s+wall/gran(?:/region)?\s+granular\s+(\S+)\s+(\S+)\s+(.*)$", ln
        )
        if m and m.group(2) in words:
            rest.add(m.group(4))
            if m.group(1) not in groups:
                raise RunFailed(f"deck.lmp: a wall fix on group {m.group(1)}, not one class")
            wall[groups[m.group(1)] - 1] = _coefficient(m.group(3), formulas, variables)
    if len(rest) > 1:
        raise RunFailed("deck.lmp: class wall fixes that differ in more than k_N")
    if np.isnan(pair).any() or np.isnan(wall).any():
        raise RunFailed("deck.lmp: a type pair without pair_coeff or a class without wall fix")
    return TypeCoefficients(pair, wall)


def data_types(data_text: str) -> np.ndarray:
    """The atom type of every atom of a data file (``Atoms # sphere``: id type ...), by id."""
    lines = data_text.splitlines()
    try:
        start = next(k for k, ln in enumerate(lines) if ln.startswith("Atoms")) + 2
    except StopIteration:
        raise RunFailed("particles.data: no Atoms section") from None
    ids, types = [], []
    for ln in lines[start:]:
        parts = ln.split()
        if not parts:
            break
        ids.append(int(parts[0]))
        types.append(int(parts[1]))
    return np.asarray(types, dtype=np.int64)[np.argsort(ids, kind="stable")]


def _strip_comment(line: str) -> str:
    """The line without a trailing ``# comment`` (a ``#`` inside quotes is kept)."""
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:k]
    return line


def logical_lines(text: str) -> list[str]:
    """The deck's commands: comments removed, ``&`` continuation lines joined."""
    out: list[str] = []
    buf = ""
    for raw in text.splitlines():
        line = _strip_comment(raw).rstrip()
        if line.endswith("&"):
            buf += line[:-1] + " "
            continue
        joined = (buf + line).strip()
        buf = ""
        if joined:
            out.append(joined)
    if buf.strip():
        out.append(buf.strip())
    return out


def deck_variables(lines: list[str]) -> dict[str, str]:
    """The deck's ``variable NAME index VALUE`` definitions (the scenario's values)."""
    out = {}
    for ln in lines:
        m = re.match(r"^variable\s+(\S+)\s+index\s+(\S+)", ln)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def _subst(text: str, variables: dict[str, str]) -> str:
    """``${name}`` replaced by the index variable's text (what LAMMPS substitutes)."""
    return re.sub(r"\$\{(\w+)\}", lambda m: variables.get(m.group(1), m.group(0)), text)


@dataclass(frozen=True)
class ChunkRule:
    """``compute ... chunk/atom bin/1d y ORIGIN DELTA [bound y LO HI] [discard D]``."""

    origin: str  # "lower" or a number
    delta_of: str  # "ly": $(ly/v_nbins), "length": $(v_length/v_nbins)
    bound: tuple[float, float] | None
    discard: str  # "mixed" (default), "yes", "no"


@dataclass(frozen=True)
class OpenBottomRule:
    """``fix park all set 1 0 region gone ...``: a disc with y <= 0 or y >= y_out is put on
    its slot (x0 + (k % cols) pitch, y0 + (k // cols) pitch), k = id - 1, at rest."""

    y_out: float
    x0: float
    y0: float
    pitch: float
    cols: int
    z0: float = 0.0  # 3-d: the slots also run along z (zcols of them)
    zcols: int = 1


@dataclass(frozen=True)
class DeckOutputs:
    """What the deck does that the numpy engine must mirror, read from its text."""

    boundary: str  # e.g. "ff pp pp" (dump header)
    wall_fix: str  # id of the fix wall/gran(/region) whose per-atom array is f_<id>[k]
    walls: tuple  # ("xplane", lo, hi), ("halfplanes" | "cone", width, half_angle), ("cylinder", D)
    lid: bool  # the periodic hopper's block-region lid over the shoulders
    chunk_rule: ChunkRule
    chunk_fix: str
    chunk_group: str
    chunk_values: tuple[str, ...]
    chunk_format: str
    chunk_file: str
    dump_columns: tuple[str, ...] | None  # None: the deck has no dump
    dump_names: tuple[str, ...] | None  # the header's names (dump_modify colname)
    dump_format: str | None
    dump_file: str | None
    park: OpenBottomRule | None = None
    outflow: tuple[str, tuple[str, ...], str] | None = None  # fix id, values, file
    variables: dict = field(default_factory=dict)
    #: every top-level wall fix as (id, atom type of its group or None for all): one
    #: ``walls`` on all discs, or ``walls_c`` on ``group class_c type c`` (radius classes)
    wall_fixes: tuple[tuple[str, int | None], ...] = ()

    @classmethod
    def parse(cls, text: str) -> DeckOutputs:
        lines = logical_lines(text)
        var = deck_variables(lines)

        def find(pattern: str, what: str) -> re.Match:
            for ln in lines:
                m = re.search(pattern, ln)
                if m:
                    return m
            raise RunFailed(f"deck.lmp: no {what} line the numpy engine can mirror")

        b = find(r"^boundary\s+(\S+)\s+(\S+)\s+(\S+)\s*$", "boundary")
        boundary = " ".join(2 * flag for flag in b.groups())
        w = find(r"^fix\s+(\S+)\s+\S+\s+(wall/gran(?:/region)?)\s+(.*)$", "fix wall/gran")
        wall_fix, wall_words = w.group(1), _subst(w.group(3), var)
        lid = False
        if w.group(2) == "wall/gran":
            xp = re.search(r"\bxplane\s+(\S+)\s+(\S+)", wall_words)
            if xp is None:
                raise RunFailed("deck.lmp: fix wall/gran without xplane")
            walls: tuple = ("xplane", float(xp.group(1)), float(xp.group(2)))
        elif re.search(r"\bregion\s+pipe\b", wall_words):  # walls_cylinder.lmp, along y
            find(r"^region\s+pipe\s+cylinder\s+y\s+(\S+\s+){3}INF\s+INF\b", "pipe cylinder")
            walls = ("cylinder", float(var["diameter"]))
        elif re.search(r"\bregion\s+cone\b", wall_words):  # walls_cone.lmp, along y
            find(r"^region\s+cone\s+cone\s+y\s.*\s0\.0\s+\$\{y_out\}\s+open 1 open 2", "cone")
            walls = ("cone", float(var["diameter"]), float(var["half_angle"]))
        else:
            # hopper.lmp: region plane half-planes through (0, 0) and (W0, 0) with normals
            # (cos t, sin t) and (-cos t, sin t), t = half_angle * PI / 180
            find(r"^region\s+\S+\s+plane\s+0\.0\s+0\.0\s+0\.0\s+\$\(v_cos_t\)", "left plane")
            find(
                r"^region\s+\S+\s+plane\s+\$\{width\}\s+0\.0\s+0\.0\s+\$\(-v_cos_t\)", "right plane"
            )
            if "half_angle" not in var or "width" not in var:
                raise RunFailed("deck.lmp: hopper walls without width / half_angle variables")
            walls = ("halfplanes", float(var["width"]), float(var["half_angle"]))
            lid = var.get("open") == "0" and float(var["half_angle"]) > 0
        groups = {}
        for ln in lines:
            gm = re.match(r"^group\s+(\S+)\s+type\s+(\d+)\s*$", ln)
            if gm:
                groups[gm.group(1)] = int(gm.group(2))
        wall_fixes = []
        for ln in lines:
            wm = re.match(r"^fix\s+(\S+)\s+(\S+)\s+wall/gran(?:/region)?\s", ln)
            if wm:
                group = wm.group(2)
                if group != "all" and group not in groups:
                    raise RunFailed(f"deck.lmp: wall fix {wm.group(1)} on group {group}")
                wall_fixes.append((wm.group(1), None if group == "all" else groups[group]))
        cc = find(r"^compute\s+(\S+)\s+\S+\s+chunk/atom\s+bin/1d\s+y\s+(.*)$", "chunk/atom")
        cwords = cc.group(2).split()
        delta_m = re.fullmatch(r"\$\((ly|v_length)/v_nbins\)", cwords[1])
        if delta_m is None:
            raise RunFailed(f"deck.lmp: bin/1d width {cwords[1]} the numpy engine cannot mirror")
        bound = None
        bm = re.search(r"\bbound\s+y\s+(\S+)\s+(\S+)", _subst(cc.group(2), var))
        if bm:
            bound = (float(bm.group(1)), float(bm.group(2)))
        dm = re.search(r"\bdiscard\s+(\S+)", cc.group(2))
        rule = ChunkRule(
            origin=cwords[0],
            delta_of="ly" if delta_m.group(1) == "ly" else "length",
            bound=bound,
            discard=dm.group(1) if dm else "mixed",
        )
        c = find(r"^fix\s+(\S+)\s+(\S+)\s+ave/chunk\s+(.*)$", "fix ave/chunk")
        words = shlex.split(c.group(3))
        # nevery nrepeat nfreq chunkID value ... keyword args
        if len(words) < 5 or words[1] != "1" or words[3] != cc.group(1):
            raise RunFailed("deck.lmp: fix ave/chunk must have nrepeat = 1 on the bin/1d chunks")
        rest = words[4:]
        values: list[str] = []
        while rest and rest[0] not in _AVE_CHUNK_KEYWORDS:
            values.append(rest.pop(0))
        opts = {rest[k]: rest[k + 1] for k in range(0, len(rest) - 1, 2)}
        if opts.get("norm", "all") != "sample" or opts.get("ave", "one") != "one":
            raise RunFailed("deck.lmp: the numpy engine mirrors fix ave/chunk norm sample ave one")
        if "file" not in opts:
            raise RunFailed("deck.lmp: fix ave/chunk writes no file")
        dump_columns = dump_names = dump_format = dump_file = None
        for ln in lines:
            d = re.search(r'(?:^|")\s*dump\s+(\S+)\s+\S+\s+custom\s+\S+\s+(\S+)\s+([^"]+)', ln)
            if d:
                dump_file = d.group(2)
                dump_columns = tuple(d.group(3).split())
                did = re.escape(d.group(1))
                f = re.search(
                    r"dump_modify\s+"
                    + did
                    + r"\s[^\"]*?format\s+line\s+(?:'([^']*)'|\"([^\"]*)\")",
                    ln,
                )
                if f is None or not re.search(r"dump_modify\s+" + did + r"\s+sort\s+id", ln):
                    raise RunFailed("deck.lmp: expected dump_modify ... sort id format line '...'")
                dump_format = f.group(1) if f.group(1) is not None else f.group(2)
                if len(dump_format.split()) != len(dump_columns):
                    raise RunFailed("deck.lmp: dump format and columns do not match")
                rename = dict(re.findall(r"\bcolname\s+([^\s\"']+)\s+([^\s\"']+)", ln))
                dump_names = tuple(rename.get(col, col) for col in dump_columns)
                break
        park = outflow = None
        if var.get("open") == "1":
            if not any(
                re.match(r"^(if\s.*)?fix\s+park\s+all\s+set\s+1\s+0\s+region\s+gone", ln)
                for ln in lines
            ):
                raise RunFailed("deck.lmp: an open bottom without the parking fix")
            park = OpenBottomRule(
                y_out=float(var["y_out"]),
                x0=float(var["park_x0"]),
                y0=float(var["park_y0"]),
                pitch=float(var["park_pitch"]),
                cols=int(var["park_cols"]),
                z0=float(var.get("park_z0", 0.0)),
                zcols=int(var.get("park_zcols", 1)),
            )
            o = find(
                r'fix\s+(\S+)\s+all\s+ave/time\s+\S+\s+1\s+\S+\s+(.*?)\s+file\s+(\S+?)"?$',
                "outflow fix ave/time",
            )
            outflow = (o.group(1), tuple(o.group(2).split()), o.group(3))
        return cls(
            boundary=boundary,
            wall_fix=wall_fix,
            walls=walls,
            lid=lid,
            chunk_rule=rule,
            chunk_fix=c.group(1),
            chunk_group=c.group(2),
            chunk_values=tuple(values),
            chunk_format=opts.get("format", " %g"),
            chunk_file=opts["file"],
            dump_columns=dump_columns,
            dump_names=dump_names,
            dump_format=dump_format,
            dump_file=dump_file,
            park=park,
            outflow=outflow,
            variables=var,
            wall_fixes=tuple(wall_fixes),
        )


def data_box(data_text: str) -> dict[str, tuple[float, float]]:
    """``{"x": (lo, hi), "y": ..., "z": ...}`` from the data file header."""
    box = {}
    for line in data_text.splitlines()[:40]:
        parts = line.split()
        if len(parts) == 4 and parts[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            box[parts[2][0]] = (float(parts[0]), float(parts[1]))
    if len(box) != 3:
        raise RunFailed("particles.data: no xlo xhi / ylo yhi / zlo zhi lines")
    return box


@dataclass(frozen=True)
class ParsedDeck:
    """What a deck and its data file say, in the model's types (see :func:`parse`)."""

    box: Box
    walls: Walls
    bins: Bins
    dump: Dump | None
    parking: tuple | None  # y_out, x0, y0, pitch, cols, z0, zcols
    types: np.ndarray
    pair_k_N: tuple[tuple[float, ...], ...] | None
    wall_k_N: tuple[float, ...] | None
    mass_convention: str  # from ``set group all <keyword> ${density}``
    density: float


def deck_masses(input_text: str) -> tuple[str, float]:
    """(``particles.mass``, density) of the deck's ``set group all KEYWORD ${density}``."""
    lines = logical_lines(input_text)
    var = deck_variables(lines)
    by_keyword = {kw: name for name, kw in LAMMPS_MASS_KEYWORD.items()}
    for ln in lines:
        m = re.match(r"^set\s+group\s+all\s+(density(?:/disc)?)\s+(\S+)\s*$", ln)
        if m:
            return by_keyword[m.group(1)], float(_subst(m.group(2), var))
    raise RunFailed("deck.lmp: no 'set group all density[/disc]' line")


def parse(input_text: str, data_text: str) -> ParsedDeck:
    """Read ``deck.lmp`` and ``particles.data`` back into the model's terms."""
    out = DeckOutputs.parse(input_text)
    box = data_box(data_text)
    typed = deck_type_coefficients(input_text)
    mass_convention, density = deck_masses(input_text)
    if out.walls[0] == "xplane":
        walls = Walls("xplane", lo=out.walls[1], hi=out.walls[2], fixes=out.wall_fixes)
    elif out.walls[0] == "cylinder":
        walls = Walls("cylinder", width=out.walls[1], fixes=out.wall_fixes)
    elif out.walls[0] == "cone":
        walls = Walls("cone", width=out.walls[1], half_angle=out.walls[2], fixes=out.wall_fixes)
    else:
        width, angle, fixes = out.walls[1], out.walls[2], out.wall_fixes
        walls = Walls("halfplanes", width=width, half_angle=angle, lid=out.lid, fixes=fixes)
    rule = out.chunk_rule
    span = box["y"][1] - box["y"][0] if rule.delta_of == "ly" else float(out.variables["length"])
    bins = Bins(
        nbins=int(out.variables["nbins"]),
        span=span,
        origin=rule.origin,
        bound=rule.bound,
        discard=rule.discard,
        values=out.chunk_values,
        fix=out.chunk_fix,
        group=out.chunk_group,
        format=out.chunk_format,
        file=out.chunk_file,
    )
    dump = None
    if out.dump_columns is not None and int(out.variables["dump_every"]) > 0:
        dump = Dump(
            int(out.variables["dump_every"]),
            out.dump_columns,
            out.dump_names,
            out.dump_format,
            out.dump_file,
        )
    park = None
    if out.park is not None:
        p = out.park
        park = (p.y_out, p.x0, p.y0, p.pitch, p.cols, p.z0, p.zcols)
    return ParsedDeck(
        box=Box(box["x"], box["y"], box["z"], out.boundary),
        walls=walls,
        bins=bins,
        dump=dump,
        parking=park,
        types=data_types(data_text),
        pair_k_N=None if typed is None else tuple(tuple(r) for r in typed.pair_k_N.tolist()),
        wall_k_N=None if typed is None else tuple(typed.wall_k_N.tolist()),
        mass_convention=mass_convention,
        density=density,
    )


def parking_of(model_parking: Parking | None) -> tuple | None:
    """The model's parking rule in the terms :func:`parse` reads back."""
    if model_parking is None:
        return None
    p = model_parking
    return (p.y_out, p.x0, p.y0, p.pitch, p.cols, p.z0, p.zcols)
