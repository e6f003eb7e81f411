"""LIGGGHTS-PUBLIC 3.8 as a second production engine (``--engine liggghts``).

* :mod:`granwaves.liggghts.mapping`: the paper's contact law (eqs. ``eq:fnormal``,
  ``eq:fshear``) onto ``model hertz/stiffness``, with its restitution errors;
* :mod:`granwaves.liggghts.deck`: :func:`render_liggghts_deck` (deck + data file);
* :mod:`granwaves.liggghts.bins`: ``fix ave/spatial`` output -> ``bins.chunk``;
* :mod:`granwaves.liggghts.engine`: the engine (a ``liggghts`` subprocess);
* :mod:`granwaves.liggghts.bundle`: cluster bundles and their collection.
"""
