"""Space-time diagrams like the paper's Fig. ``fig:mdtube``.

One horizontal line of boxes per sample, time running down, the leftmost box the
bottom bin. Density: white at ``d_l`` to black at ``d_u`` (paper: 0 and 30 for tubes; hoppers
get percentile bounds, as the paper chose its hopper grey scales for contrast).
Velocity: the bin's mean vertical velocity minus the centre-of-mass velocity,
white at ``+v_l`` to black at ``-v_l`` (paper: v_l = 60 cm/s); an empty bin has no
velocity and is drawn in colour, as missing.

The pictures are drawn with Pillow (imported in 0.05 s) rather than matplotlib's
pyplot (0.4 s to import, 0.7 s per run with drawing): a default ``granwaves run``
then costs little more than the simulation (``benchmarks/bench_run.py``).
"""

from __future__ import annotations

import functools
import importlib
import io
import math
import tomllib
from pathlib import Path

import numpy as np

from granwaves.errors import InputError
from granwaves.fields import Fields
from granwaves.rundir import FIELDS_FILE, SPEC_FILE, atomic_write_bytes

DEFAULT_D_LOWER = 0.0
DEFAULT_D_UPPER = 30.0
DEFAULT_V_LIMIT = 60.0

#: picture size (pixels) and the plot area's margins: left, top, right, bottom
SIZE = (480, 720)
MARGINS = (64, 62, 96, 50)
#: RGB of a bin that holds no disc (velocity picture: no velocity to draw)
MISSING_RGB = (222, 120, 120)


def relative_velocity(fields: Fields) -> np.ndarray:
    """v_i - v_cm per sample (NaN in empty bins; v_cm: :meth:`Fields.cm_velocity`)."""
    return fields.vy - fields.cm_velocity()[:, None]


def density_unit(fields: Fields) -> str:
    """The density's unit: per bin area in 2-d, per slice volume in 3-d (solid_fraction)."""
    per = "volume" if "solid_fraction" in fields.extra else "area"
    return f"particles per unit {per}"


def density_bounds(fields: Fields) -> tuple[float, float]:
    """The grey-scale bounds (d_l, d_u) when none are given.

    Tubes: the paper's 0 and 30 (Fig. ``fig:mdtube``). Hoppers, whose bins differ in
    area and start near the full lattice: as the paper does there ("grayscales chosen
    to show clear contrast ... by controlling d_l and d_u"), the 2nd and 98th
    percentiles of the density, occupied bins only.
    """
    if np.allclose(fields.area, fields.area[0]) and "solid_fraction" not in fields.extra:
        return DEFAULT_D_LOWER, DEFAULT_D_UPPER  # (3-d slices: percentiles, as hoppers)
    n = fields.density[fields.count > 0]
    if n.size == 0:
        return DEFAULT_D_LOWER, DEFAULT_D_UPPER
    lo, hi = np.percentile(n, [2.0, 98.0])
    return float(lo), float(max(hi, lo + 1e-9))


def nice_ticks(lo: float, hi: float, most: int = 6) -> list[float]:
    """Round tick values (1, 2, 5 x 10^k steps) inside [lo, hi]."""
    if not hi > lo:
        return [lo]
    raw = (hi - lo) / most
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return [first + k * step for k in range(int((hi - first) / step + 1e-9) + 1)]


def _grey(values: np.ndarray, vmin: float, vmax: float, white_at_low: bool) -> np.ndarray:
    """Grey levels 0..255 (uint8) of ``values`` between vmin and vmax."""
    with np.errstate(invalid="ignore"):
        u = np.clip((values - vmin) / (vmax - vmin), 0.0, 1.0)
    level = 1.0 - u if white_at_low else u
    return np.rint(np.nan_to_num(level) * 255).astype(np.uint8)


def warm_up() -> None:
    """Import Pillow and load its fonts ahead of drawing (a runner does this in a thread
    while the engine runs, so the pictures cost only their drawing at the end)."""
    # lazy: PIL +8.9 ms at import (bench_imports.py)
    from PIL import Image

    importlib.import_module("PIL.ImageDraw")  # loaded now, used by the drawing
    Image.preinit()  # the PNG writer
    _font(11), _font(13)  # the sizes spacetime_png draws with


@functools.cache
def _font(size: int):
    # lazy: PIL +9.8 ms at import (bench_imports.py)
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size)
    except TypeError:  # Pillow < 10.1: a fixed bitmap font
        return ImageFont.load_default()


def _label(v: float) -> str:
    return f"{v:.6g}" if abs(v) >= 1e-9 else "0"


def spacetime_png(
    image: np.ndarray,
    fields: Fields,
    vmin: float,
    vmax: float,
    white_at_low: bool,
    title: str,
    colorbar_label: str,
) -> bytes:
    """A space-time picture (samples down, bins across) with axes, colour bar and
    title, as PNG bytes; NaN entries are drawn in :data:`MISSING_RGB`."""
    # lazy: PIL +11 ms at import (bench_imports.py)
    from PIL import Image, ImageDraw

    width, height = SIZE
    left, top, right, bottom = MARGINS
    pw, ph = width - left - right, height - top - bottom
    grey = _grey(image, vmin, vmax, white_at_low)
    rgb = np.repeat(grey[:, :, None], 3, axis=2)
    rgb[np.isnan(image)] = MISSING_RGB
    picture = Image.fromarray(rgb, "RGB").resize((pw, ph), Image.NEAREST)
    canvas = Image.new("RGB", SIZE, "white")
    canvas.paste(picture, (left, top))
    draw = ImageDraw.Draw(canvas)
    small, big = _font(11), _font(13)
    draw.rectangle((left - 1, top - 1, left + pw, top + ph), outline="black")

    x0, x1 = float(fields.edges[0]), float(fields.edges[-1])
    for x in nice_ticks(x0, x1):
        px = left + (x - x0) / (x1 - x0) * pw
        draw.line((px, top + ph, px, top + ph + 4), fill="black")
        draw.text((px, top + ph + 6), _label(x), fill="black", font=small, anchor="ma")
    draw.text(
        (left + pw / 2, height - 18), "height y (cm): bottom bin on the left", "black", small, "ma"
    )
    t0, t1 = float(fields.time[0]), float(fields.time[-1])
    for t in nice_ticks(t0, t1) if t1 > t0 else [t0]:
        py = top + ((t - t0) / (t1 - t0) * ph if t1 > t0 else 0)
        draw.line((left - 5, py, left - 1, py), fill="black")
        draw.text((left - 7, py), _label(t), fill="black", font=small, anchor="rm")
    _vertical_text(canvas, "time (s)", (6, top + ph / 2), small)

    for k, line in enumerate(title.splitlines()[:3]):
        draw.text((width / 2, 8 + 17 * k), line, fill="black", font=big, anchor="ma")

    bx, bw = left + pw + 14, 14
    ramp = np.linspace(vmax, vmin, ph)[:, None].repeat(bw, axis=1)
    bar = _grey(ramp, vmin, vmax, white_at_low)
    canvas.paste(Image.fromarray(bar, "L").convert("RGB"), (bx, top))
    draw.rectangle((bx - 1, top - 1, bx + bw, top + ph), outline="black")
    for v in nice_ticks(min(vmin, vmax), max(vmin, vmax)):
        py = top + (vmax - v) / (vmax - vmin) * ph
        draw.line((bx + bw, py, bx + bw + 4, py), fill="black")
        draw.text((bx + bw + 6, py), _label(v), fill="black", font=small, anchor="lm")
    _vertical_text(canvas, colorbar_label, (width - 18, top + ph / 2), small)
    if np.isnan(image).any():
        draw.rectangle((bx, top + ph + 8, bx + bw, top + ph + 20), fill=MISSING_RGB)
        draw.text((bx + bw + 4, top + ph + 14), "empty", fill="black", font=small, anchor="lm")
    buf = io.BytesIO()
    canvas.save(buf, format="PNG", compress_level=3)  # level 6 takes twice as long
    return buf.getvalue()


def _vertical_text(canvas, text: str, centre: tuple[float, float], font) -> None:
    """Draw ``text`` rotated by 90 degrees (reading upwards) centred at ``centre``."""
    # lazy: PIL +11 ms at import (bench_imports.py)
    from PIL import Image, ImageDraw

    box = ImageDraw.Draw(canvas).textbbox((0, 0), text, font=font)
    w, h = box[2] - box[0] + 2, box[3] - box[1] + 4
    label = Image.new("RGB", (w, h), "white")
    ImageDraw.Draw(label).text((1 - box[0], 2 - box[1]), text, fill="black", font=font)
    label = label.rotate(90, expand=True)
    canvas.paste(label, (int(centre[0] - label.width / 2), int(centre[1] - label.height / 2)))


def run_title(directory: str | Path) -> str:
    """The run and its main parameters, from its ``spec.toml`` (just the name without)."""
    directory = Path(directory)
    name = directory.resolve().name
    try:
        # lazy: granwaves.model +21 ms at import (bench_imports.py)
        from granwaves.model import ScenarioModel

        spec = tomllib.loads((directory / SPEC_FILE).read_text())
        m = ScenarioModel.from_spec(spec)
        g, p, c, r = m.geometry, m.particles, m.contact, m.run
        law = f"gamma_n = {c.gamma_n:g}, mu = {c.mu:g}"
        if m.material_law is not None:  # Hertz-Mindlin (granwaves.material_law)
            mat = m.material
            law = f"Hertz-Mindlin E = {mat.youngs_modulus:g} Pa, e = {mat.restitution:g}, "
            law += f"mu = {mat.friction:g}"
        return (
            f"{name}\n{g.label} {g.boundary}: N = {p.count}, {'WD'[g.dimension - 2]} = "
            f"{g.width:g}, L = {g.length:g}\n{law}, "
            f"seed {p.seed}, {r.steps} steps of {r.dt:g} s"
        )
    except (OSError, KeyError, TypeError, ValueError):
        return name


def plot_density(
    fields: Fields,
    path: str | Path,
    d_lower: float | None = None,
    d_upper: float | None = None,
    title: str = "",
):
    """``density.png``: n_i = count / bin area, white at d_lower, black at d_upper
    (defaults: :func:`density_bounds`)."""
    auto_lo, auto_hi = density_bounds(fields)
    d_lower = auto_lo if d_lower is None else d_lower
    d_upper = auto_hi if d_upper is None else d_upper
    heading = "density" + (f": {title}" if title else "")
    png = spacetime_png(
        fields.density, fields, d_lower, d_upper, True, heading, density_unit(fields)
    )
    _save(png, path)


def plot_velocity(fields: Fields, path: str | Path, v_limit=DEFAULT_V_LIMIT, title: str = ""):
    """``velocity.png``: v_i - v_cm, white at +v_limit, black at -v_limit; empty bins
    in colour (missing)."""
    heading = "velocity v - v_cm" + (f": {title}" if title else "")
    png = spacetime_png(
        relative_velocity(fields), fields, -v_limit, v_limit, False, heading, "v - v_cm (cm/s)"
    )
    _save(png, path)


def _save(png: bytes, path: str | Path) -> None:

    atomic_write_bytes(path, png)


def check_bounds(d_lower: float | None, d_upper: float | None, v_limit: float | None) -> None:
    """Finite grey-scale bounds, d_lower < d_upper, v_limit > 0 (InputError naming the flag)."""

    for flag, value in (("--d-lower", d_lower), ("--d-upper", d_upper), ("--v-limit", v_limit)):
        if value is not None and not math.isfinite(value):
            raise InputError(f"{flag} must be a finite number, got {value}")
    if d_lower is not None and d_upper is not None and not d_lower < d_upper:
        raise InputError(f"--d-lower ({d_lower}) must be below --d-upper ({d_upper})")
    if v_limit is not None and not v_limit > 0:
        raise InputError(f"--v-limit must be positive, got {v_limit}")


def plot_run(directory: str | Path, fields: Fields | None = None, **bounds) -> list[Path]:
    """Draw ``density.png`` and ``velocity.png`` of a run directory; return their paths.

    ``fields``: the run's fields when the caller holds them (else read from the directory).
    """
    directory = Path(directory)
    check_bounds(bounds.get("d_lower"), bounds.get("d_upper"), bounds.get("v_limit"))
    fields = Fields.load(directory / FIELDS_FILE) if fields is None else fields
    title = run_title(directory)
    d_kw = {k: bounds[k] for k in ("d_lower", "d_upper") if bounds.get(k) is not None}
    v_kw = {k: bounds[k] for k in ("v_limit",) if bounds.get(k) is not None}
    lo, hi = density_bounds(fields)
    if not d_kw.get("d_lower", lo) < d_kw.get("d_upper", hi):
        raise InputError(
            f"the density bounds are inverted: --d-lower {d_kw.get('d_lower', lo)} is not "
            f"below --d-upper {d_kw.get('d_upper', hi)}"
        )
    plot_density(fields, directory / "density.png", title=title, **d_kw)
    plot_velocity(fields, directory / "velocity.png", title=title, **v_kw)
    return [directory / "density.png", directory / "velocity.png"]
