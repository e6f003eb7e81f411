"""The paper's section "Theoretical Approach" as pure functions (no I/O).

* :mod:`~granwaves.theory.dispersion`: eq. ``eq:wk`` (model force eq. ``eq:force``)
  and the tube relation eq. ``eq:omega``; phase speeds, growth rates, stability.
* :mod:`~granwaves.theory.continuum`: eq. ``eq:motion`` with eq. ``eq:force`` by
  staggered leapfrog, as in Fig. ``fig:dvsk``; pulse speed and growth rate.
* :mod:`~granwaves.theory.tube`: eq. ``eq:terminal``, ``eq:rekvel``,
  ``eq:rekvelmu``, v_c, ``eq:vtp`` and the stagnant-zone spacing ``eq:tubesep``.
* :mod:`~granwaves.theory.hopper`: eq. ``eq:hopsol`` (first order in theta), its
  residuals in eq. ``eq:hopsteady``/``eq:hop1`` and U_h of eq. ``eq:hopgroup``.
* :mod:`~granwaves.theory.laws`: the Bagnold laws f_ij(p) (power laws f0 p^m) and
  closures measured from a simulation (issue 26), with their jackknife band.
* :mod:`~granwaves.theory.measured`: eq. ``eq:motion`` with measured f(rho, V) and
  sigma(rho, V): the uniform flow, J' and eq. ``eq:omega`` generalised;
  :mod:`~granwaves.theory.closure_continuum` integrates it.
* :mod:`~granwaves.theory.figures`: omega(k) and the space-time picture.

Where the paper's printed equations are off, each module's docstring says so
and the code follows the corrected algebra (the printed forms are kept as
``*_as_printed`` where useful). ``granwaves theory ...`` is the command line.
"""
