"""Everything that touches a file: atomic writes, NetCDF contents, the run folder and its lock,
the output folder check, the mesh cache, reading a workspace, result names and stage keys."""
