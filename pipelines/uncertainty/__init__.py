"""Uncertainty carried to the results: the uncertain inputs drawn (:mod:`.samples`) and each
drawn robot solved over the study's grid, its tips' bands (:mod:`.bands`)."""
