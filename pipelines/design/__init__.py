"""``softreach design``: optimise a module's config keys for a result at a load case, under
limits, with the exact sensitivities of the rod's equilibrium (:mod:`rodsim.sensitivity`)."""
