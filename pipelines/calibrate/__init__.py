"""The calibrate stage: the rod's parameters fitted to tip data, with their uncertainty.

:mod:`.data` reads the tip data (measurements, the study's tables, a fit, a workspace or a
validation); :mod:`.parameters` says what may be fitted and checks a request before any solve;
:mod:`.model` is the rod solved at the data by the loading protocol; :mod:`.least_squares`
fits it (Levenberg-Marquardt in the log-parameters); :mod:`.profiles` gives the profile
intervals and :mod:`.identifiability` what the data cannot tell apart; :mod:`.result` holds
the result and its warnings; :mod:`.fit` runs all of it per law; :mod:`.files` is the content
of ``calibration.json``, ``residuals.csv`` and ``calibrated.toml``.
"""
