"""The fourth-order shooting solver against the discrete one and the published peer (issue 15).

On the default robot and the study's 13 x 21 grid (Fe 0..6 N along -z, Fc 0..10 N, step
0.5 N, snake order), single thread: the grid's max tip error against a reference of 1000 RK4
steps (the peer's way of measuring), the warm cost a case of a whole path, the set-up of a
rod and load family (once per rod: a sweep's paths share it), and the cost of a single solve
from Python (cold: from the straight rod; warm: from the last case), for several
RK4 step counts; then the smallest step counts that reach 1e-6 m and 1e-8 m side by side with
the discrete solver and the peer (JohnDTill/ContinuumRobotExamples, Cpp_5 / Cpp_3, C++).

The peer's figures are the ones measured in the issue unless given on the command line (the
peer is not part of this project: build and measure it outside, then pass its numbers):

    .venv/bin/python benchmarks/shooting_vs_peer.py \\
        --peer "Cpp_5 7 steps=6.3e-7:7.2" --peer "Cpp_5 20 steps=1.0e-8:19.8"

Timings are best-of-N wall times on a shared machine: compare the ratios printed side by side.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import LoadFamily, Loads, Rod, SolverSettings, snake_order, solve_path
from rodsim.shooting import ShootingSolver, solve_path_shooting

#: The peer's numbers as measured in issue 15: label -> (grid max tip error m, warm us a case).
PEER_ISSUE = {
    "Cpp_3 (3D) 39 steps": (3.1e-7, 58.5),
    "Cpp_5 (planar) 7 steps": (6.3e-7, 7.2),
    "Cpp_5 (planar) 20 steps tol 1e-16": (1.0e-8, 19.8),
}
#: The discrete solver (50 elements, warm, no stability check) on the issue's machine, s a case.
ISSUE_DISCRETE_50 = 45.8e-6
UNITS = (Loads(tip_force=np.array([0.0, 0.0, -1.0])), Loads(chamber_forces=(np.array([1.0]),)))
FAMILY = LoadFamily(UNITS)
TARGETS = (1e-6, 1e-8)
#: A Newton tolerance still well below the RK4 error at both targets.
LOOSE_TOLERANCE = 1e-8


def study_grid() -> np.ndarray:
    fe = np.arange(0.0, 6.0 + 1e-9, 0.5)
    fc = np.arange(0.0, 10.0 + 1e-9, 0.5)
    cases = np.array(np.meshgrid(fe, fc, indexing="ij")).reshape(2, -1).T
    return cases[snake_order((len(fe), len(fc)))]


def best(run, repeats: int) -> float:
    run()  # compile / warm up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def path_cost(
    rod: Rod, cases, steps: int | None, check: bool, repeats: int, tolerance: float | None = None
):
    """(seconds a case, the path) of a warm path by shooting (``steps``) or discrete (None);
    Newton's relative tolerance the solver's default unless given."""
    settings = SolverSettings(check_stability=check)
    if tolerance is not None:
        settings = SolverSettings(check_stability=check, relative_tolerance=tolerance)
    if steps is None and "method" in SolverSettings.__dataclass_fields__:
        settings = SolverSettings(check_stability=check, method="discrete")
    if steps is None:

        def run():
            return solve_path(rod, FAMILY, cases, settings=settings)
    else:
        # the set-up of a rod and load family is made once (as rodsim.solve_paths does for a
        # sweep's many paths) and timed on its own in main()
        solver = ShootingSolver(rod, FAMILY, settings, steps)

        def run():
            return solve_path_shooting(rod, FAMILY, cases, solver=solver)

    return best(run, repeats) / len(cases), run()


def single_costs(rod: Rod, cases, steps: int, repeats: int) -> dict[str, float]:
    """Seconds a single solve from Python: cold (from the straight rod) and warm (from the
    previous case of the grid), mean over the grid; and the compiled work alone."""
    from rodsim._shooting_kernels import solve_one

    solver = ShootingSolver(rod, FAMILY, SolverSettings(check_stability=False), steps=steps)

    def cold():
        for values in cases:
            solver.solve(values, cold=True)

    def warm():
        for values in cases:
            solver.solve(values)

    params = np.column_stack([np.ones(len(cases)), cases])

    def compiled():
        for p in params:
            solve_one(
                *solver.packed,
                p,
                solver.state,
                solver.have_jacobian,
                solver.positions,
                solver.directors,
            )

    out = {
        "cold": best(cold, repeats) / len(cases),
        "warm": best(warm, repeats) / len(cases),
        "warm, compiled part": best(compiled, repeats) / len(cases),
    }
    out["overhead"] = out["warm"] - out["warm, compiled part"]
    return out


def parse_peer(items: list[str] | None) -> dict[str, tuple[float, float]]:
    if not items:
        return PEER_ISSUE
    peer = {}
    for item in items:
        label, numbers = item.rsplit("=", 1)
        error, micros = numbers.split(":")
        peer[label] = (float(error), float(micros))
    return peer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--peer", action="append", help='"label=tip_error_m:us_a_case"')
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    peer = parse_peer(args.peer)

    rod = build_rod(default_config())
    cases = study_grid()
    print(f"default robot: {rod.elements} elements, {rod.constitutive} law, {len(cases)} cases")
    reference = solve_path_shooting(
        rod, FAMILY, cases, settings=SolverSettings(check_stability=False), steps=1000
    ).tip

    print("\nshooting (RK4, fourth order), warm path, no stability check:")
    print("  steps   max tip error m   us a case   Newton its a case")
    rows = {}
    for steps in (4, 6, 8, 10, 12, 16, 20, 24, 32, 48):
        cost, path = path_cost(rod, cases, steps, False, args.repeats)
        error = float(np.abs(path.tip - reference).max())
        rows[steps] = (error, cost)
        its = path.iterations.mean()
        print(f"  {steps:5d}   {error:15.2e}   {cost * 1e6:9.1f}   {its:.2f}")
    orders = [
        np.log(rows[a][0] / rows[b][0]) / np.log(b / a)
        for a, b in ((8, 16), (16, 32))
        if rows[b][0] > 0
    ]
    print("  observed order: " + ", ".join(f"{o:.2f}" for o in orders))
    plain = SolverSettings(check_stability=False)
    setup = best(lambda: ShootingSolver(rod, FAMILY, plain, 6).discrete_basis(), args.repeats)
    print(f"  set-up of a rod and its loads (once per rod, not above): {setup * 1e6:.0f} us")

    print("\ndiscrete (second order), warm path, no stability check:")
    discrete = {}
    for n in (50, 400):
        big = Rod(
            tuple(type(m)(m.length, n, m.section) for m in rod.modules),
            base_position=rod.base_position,
            base_directors=rod.base_directors,
            constitutive=rod.constitutive,
            actuation=rod.actuation,
        )
        cost, path = path_cost(big, cases, None, False, max(2, args.repeats // 3))
        error = float(np.abs(path.tip - reference).max())
        discrete[n] = (error, cost)
        print(f"  {n} elements: max tip error {error:.2e} m, {cost * 1e6:.1f} us a case")

    print("\nside by side at matched accuracy (warm us a case on the grid):")
    for target in TARGETS:
        steps = min((s for s, (e, _) in rows.items() if e <= target), default=None)
        if steps is None:
            print(f"  {target:.0e} m: not reached")
            continue
        error, cost = rows[steps]
        checked, _ = path_cost(rod, cases, steps, True, max(2, args.repeats // 2))
        single = single_costs(rod, cases, steps, max(2, args.repeats // 2))
        print(
            f"  {target:.0e} m: shooting {steps} steps ({error:.1e} m): {cost * 1e6:.1f} us a case "
            f"({checked * 1e6:.1f} with the stability check)"
        )
        print(
            "           single solve from Python: "
            + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in single.items())
        )
        # the default Newton tolerance (1e-10 of the torque scale) sits far below the RK4 error;
        # the peer chose its own (its 1e-8 m row: 1e-16)
        loose, path = path_cost(rod, cases, steps, False, args.repeats, LOOSE_TOLERANCE)
        print(
            f"           Newton to {LOOSE_TOLERANCE:g} of the torque scale: {loose * 1e6:.1f} us a"
            f" case ({float(np.abs(path.tip - reference).max()):.1e} m)"
        )
        for label, (peer_error, peer_cost) in peer.items():
            if peer_error <= 3 * target and peer_error >= target / 30:
                print(f"           peer {label}: {peer_error:.1e} m, {peer_cost:.1f} us a case")
    # the machine is shared: the discrete solver's time here against the issue's (same code,
    # measured beside the peer there) scales this run's figures to the peer's machine
    scale = ISSUE_DISCRETE_50 / discrete[50][1]
    for target in TARGETS:
        steps = min((s for s, (e, _) in rows.items() if e <= target), default=None)
        if steps is not None:
            print(
                f"  {target:.0e} m, scaled by the discrete solver's time to the issue's machine"
                f" (x{scale:.2f}): shooting {rows[steps][1] * scale * 1e6:.1f} us a case"
            )
    print(
        f"  discrete 50 elements: {discrete[50][0]:.1e} m, {discrete[50][1] * 1e6:.1f} us a case;"
        f" 400 elements: {discrete[400][0]:.1e} m, {discrete[400][1] * 1e6:.1f} us a case"
    )
    print("  (peer figures: " + ("the issue's" if not args.peer else "given") + ")")


if __name__ == "__main__":
    main()
