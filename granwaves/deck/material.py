"""The deck's words for the Hertz-Mindlin material law (contact.model = "hertz_mindlin",
:mod:`granwaves.material_law`): contact.lmp ``[material]`` and the integrator."""

from __future__ import annotations

from granwaves import templates
from granwaves.deck.model import DeckModel


def _g(x: float) -> str:
    return f"{x:.6g}"


def material_block(model: DeckModel) -> str:
    """contact.lmp ``[material]``: the law's constants in the comments, one ``pair_coeff
    * *`` with :meth:`granwaves.material_law.HertzMindlin.lammps_args` (the wall fixes say
    the wall words of the same method)."""
    law = model.material
    assert law is not None and model.scenario is not None
    s = model.scenario.material
    e, mu, mu_r = law.side(False)
    we, wmu, wmu_r = law.side(True)
    if mu_r > 0 or wmu_r > 0:
        rolling = (
            f"sds k_roll gamma_roll mu_roll: k_roll = {_g(law.k_roll)} dyn/cm,\n"
            f"#               gamma_roll = {_g(law.gamma_roll)} g/s, mu_roll = {_g(mu_r)} "
            f"(wall {_g(wmu_r)}),\n#               torque capped at R* mu_roll |F_n|"
        )
    else:
        rolling = "none (material.rolling_friction = 0)"
    values = {
        "E_si": _g(s.youngs_modulus),
        "E": _g(law.E),
        "nu": _g(law.nu),
        "E_star": _g(law.effective_modulus),
        "G_star": _g(law.effective_shear_modulus),
        "e_pp": _g(e),
        "e_wall": _g(we),
        "mu_pp": _g(mu),
        "mu_wall": _g(wmu),
        "x_gammat": _g(law.x_gammat),
        "rolling": rolling,
        "pair_model": law.lammps_args(wall=False),
    }
    return templates.section("contact.lmp", "material", values)


def integrator(model: DeckModel) -> str:
    """``fix integrate all ...``: nve, or nve/sphere when the deck rotates; discs
    (particles.mass = "disc", 2-d) rotate with a disc's inertia m r^2 / 2
    (``nve/sphere disc``), under either contact law."""
    if not model.run.rotation:
        return "nve"
    if model.particles.mass_convention == "disc" and model.geometry.dimension == 2:
        return "nve/sphere disc"
    return "nve/sphere"


#: flow.lmp's integration heading: the paper's law's, and the material law's
INTEGRATION_TITLE = "# ---- integration: velocity Verlet without rotation (paper: no rotation) ----"
MATERIAL_INTEGRATION_TITLE = (
    "# ---- integration: velocity Verlet with rotation (Hertz-Mindlin law) -------"
)


def integration_title(model: DeckModel) -> str:
    """flow.lmp's heading of the integration block (the paper's decks: as they were)."""
    return INTEGRATION_TITLE if model.material is None else MATERIAL_INTEGRATION_TITLE
