"""The sweep stage: the rod solved over a study's axes, every state's stability certified.

:mod:`pipelines.sweep.solve` cuts the study into tasks (blocks of load paths of one robot),
solves them by the loading protocol of :mod:`pipelines.model` on an executor and lays the
results out on the study's axes; :mod:`pipelines.sweep.workspace` is the content of
``workspace.nc``; :mod:`pipelines.sweep.reach3d` the reachable volume of a study over three
chambers (``reach3d.json``).
"""
