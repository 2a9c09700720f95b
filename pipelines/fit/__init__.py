"""The fit stage: polynomial surrogates of a workspace's tip displacements, with measured errors.

:func:`fit_study` fits every robot of a study over two of its axes (default ``Fe`` and ``Fc``),
each by :func:`fit_workspace` (:mod:`pipelines.fit.workspace`): least squares in a scaled
Legendre basis (:mod:`pipelines.fit.surrogate`, the one evaluator of a polynomial), the order
fixed or chosen by leave-one-out cross-validation, with interpolation and extrapolation checks
(:mod:`pipelines.fit.checks`) and, for the study's own axes, its Tables 1-2 beside ours
(:mod:`pipelines.fit.tables`). :mod:`pipelines.fit.files` is the content of ``fit.json`` and
``coefficients.csv``; ``pipelines.stages`` writes them.
"""
