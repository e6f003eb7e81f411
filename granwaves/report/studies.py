"""The report's studies, one module per topic, in the order of the paper.

Each study runs (or collects) its sweep file of ``workflows/``, analyses each point's
seeds with :func:`granwaves.analysis.pipeline.analyze_point` and returns
:class:`~granwaves.report.common.Section` objects: the paper's number or claim, ours,
a verdict ("agrees" / "differs" with the reason) and the figures.

* :mod:`.theory`       Fig. dvsk
* :mod:`.tubes`        Fig. mdtube, Table vdense, Fig. fdtube, Fig. dtube
* :mod:`.closures`     the paper's theory with its simulation's closures (issue 26)
* :mod:`.long_states`  long-lived states of the mean flow (issue 23)
* :mod:`.friction`     Fig. mdstube, the mu_wp regimes, open question (b)
* :mod:`.regime_map`   the regime map per start and tangential law, Janssen, mu_wp = 0.6 long
* :mod:`.janssen_pipe` Janssen's law in a pipe (3-d, issue 25; not in --quick)
* :mod:`.hoppers`      Fig. mdhop, Table vhop, Fig. dhopper, Fig. mdohop
* :mod:`.beverloo`     Beverloo's law: the open wedge (2-d) and cone (3-d) (issue 25)
* :mod:`.questions`    open questions (a) and (c)
* :mod:`.air`          air: the paper's mechanism tested (issue 27)
* :mod:`.contact_law`  the paper-exact contact law
* :mod:`.unstated`     what the paper left unstated: the calibration (issue 15)
"""

from __future__ import annotations

from granwaves.report.air import air_mechanism
from granwaves.report.beverloo import beverloo
from granwaves.report.closures import theory_with_closures
from granwaves.report.contact_law import paper_exact_contact
from granwaves.report.friction import mu_wp_regimes, question_b, static_friction
from granwaves.report.hoppers import hopper_sections
from granwaves.report.janssen_pipe import janssen_pipe
from granwaves.report.long_states import long_states
from granwaves.report.questions import question_a, question_c
from granwaves.report.regime_map import friction_map_sections
from granwaves.report.theory import fig_dvsk
from granwaves.report.tubes import fig_dtube, tube_sections
from granwaves.report.unstated import what_the_paper_left_unstated

STUDIES = (
    fig_dvsk,
    tube_sections,
    long_states,
    fig_dtube,
    theory_with_closures,
    static_friction,
    mu_wp_regimes,
    friction_map_sections,
    janssen_pipe,
    hopper_sections,
    beverloo,
    question_a,
    question_b,
    question_c,
    air_mechanism,
    paper_exact_contact,
    what_the_paper_left_unstated,
)
