"""Where the work runs: inline, a local process pool or a Dask cluster, stoppable, with progress.

Results never depend on it: every executor yields ``(index, result)`` and a stage places
results by index.
"""
