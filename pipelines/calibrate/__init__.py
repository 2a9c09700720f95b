"""The calibrate stage: the rod's parameters fitted to tip data, with their uncertainty.

:mod:`pipelines.calibrate.data` reads the tip data (measurements, the study's tables, a fit, a
workspace or a validation); :mod:`pipelines.calibrate.fit` fits the parameters
(Levenberg-Marquardt, profile intervals, identifiability); :mod:`pipelines.calibrate.files` is
the content of ``calibration.json``, ``residuals.csv`` and ``calibrated.toml``.
"""
