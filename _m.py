import numpy as np
from tests.rodsim.test_sensitivity import *
for seed in (0,1,2):
    build, p = random_robot(seed)
    eq = solve(*build(p), settings=TIGHT)
    out = sensitivities(build, p, eq, marker_arc_lengths=MARKERS, marker_offsets=OFFSETS)
    ref = resolved_differences(build, p, lambda rod, loads, s: np.vstack([s.tip, marker_positions(rod, s, MARKERS, OFFSETS)]))
    comp = np.concatenate([out.d_tip[None], out.d_markers], axis=0)
    g, w = effects(comp, p), effects(ref, p)
    colmax = np.abs(w).max(axis=(0,1)); err = np.abs(g-w).max(axis=(0,1))
    big = colmax > 1e-9
    print(seed, "pos: rel err (effect>1e-9 m) max", (err/colmax)[big].max(), " abs err small cols", err[~big].max() if (~big).any() else None, "overall abs", err.max(), "min effect", colmax.min())
    mref = resolved_differences(build, p, dense_margin)
    ge, we = effects(out.d_margin, p), effects(mref, p)
    e = np.abs(ge-we); rel = e/np.abs(we)
    print("   margin abs err max", e.max(), "rel err on effects>1e-2:", rel[np.abs(we)>1e-2].max(), "rel all", rel.max())
