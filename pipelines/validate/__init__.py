"""The validate stage: the 3D FEM (femcheck) against the rod at chosen points of the workspace.

:mod:`pipelines.validate.stage` runs it: the points, the module's FEM (geometry, materials,
mesh), the warm-started solves and their records, the rods compared, ``validation.nc``'s
content. :mod:`pipelines.validate.identify` is the rod identified from small-load responses,
:mod:`pipelines.validate.probes` the FEM's side of it and the gain law,
:mod:`pipelines.validate.bands` the spread over uncertain FEM inputs.
"""
