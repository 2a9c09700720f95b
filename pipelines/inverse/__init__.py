"""The inverse problem: the chamber force(s) that put the tip where it is asked.

:mod:`pipelines.inverse.tip_x` finds chamber 1's force for a tip x under a tip load (the
study's 2D inverse: the surrogate's guess refined on the rod); :mod:`pipelines.inverse.tip_3d`
the three chamber forces for a tip position (solved on the rod from the nearest grid tips);
:mod:`pipelines.inverse.run_files` reads what both need from a finished run folder.
"""
