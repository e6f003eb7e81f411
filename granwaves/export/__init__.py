"""Exports of a run directory for viewers (issue 25, item 7): ``granwaves export DIR --vtk``.

* :mod:`granwaves.export.walls`: each geometry's walls as a surface (the 2-d tube's and
  wedge's planes, the pipe's cylinder);
* :mod:`granwaves.export.vtk`: the particles of every dump frame and the walls as VTK
  XML files (meshio), and the ``.pvd`` time series ParaView opens.
"""
