"""From a validated config to rodsim objects, and the loading protocol, once.

The robot (:func:`build_rod`), its loads as a linear family (:func:`load_family`), the solver's
settings, the one conversion between chamber force and pressure (:func:`chamber_pressure`),
and the study's loading protocol: the state at a load case is the one reached quasi-statically
from the unloaded, straight rod, pressurised first at Fe = 0 (:func:`pressurise`), then loaded
in Fe at that chamber state (:func:`load_paths`). The sweep, the calibration, the validation's
rods and the inverse all solve through these two functions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

import rodsim
from pipelines.config import Chambers, Config, Material, Shape, Stiffness
from pipelines.config.axes import axes_of
from pipelines.config.units import is_pressure
from pipelines.errors import UserError
from rodsim import (
    LoadFamily,
    Loads,
    Module,
    Rod,
    Section,
    Solution,
    SolverSettings,
    chamber_layout,
    frame_from_direction,
    snake_order,
    solve_path,
    solve_paths,
    tube_bundle,
)


def chamber_pressure(force: float | np.ndarray, area: float) -> float | np.ndarray:
    """Chamber pressure from the chamber force: ``p = F / A`` [Pa].

    The one place where the study's chamber force ``Fc`` [N] and the air pressure meet;
    ``area`` is the bore area of one chamber, :attr:`rodsim.Section.chamber_area` [m^2].

    Examples
    --------
    >>> round(chamber_pressure(2.0, np.pi * 0.004**2))
    39789
    """
    if not area > 0.0:
        raise UserError("chamber_area", area, "a positive area in m^2")
    return force / area


def chamber_angles(chambers: Chambers) -> list[float]:
    """The chambers' angles about the axis, degrees from d1 toward d2: ``angles`` when given,
    else :func:`rodsim.chamber_layout`'s (chamber 1 at 180, equally spaced).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> chamber_angles(default_config().robot.chambers)
    [180.0, 300.0, 420.0]
    """
    if chambers.angles is not None:
        return [float(a) for a in chambers.angles]
    # degrees to 9 decimals, as the config's angles are compared: 300.0, not 299.99999999999994
    return [round(float(a), 9) for a in np.degrees(rodsim.chamber_angles(chambers.count))]


def chamber_positions(chambers: Chambers) -> np.ndarray:
    """The chambers' centres (count, 2) in the section frame (d1, d2), m, at
    :func:`chamber_angles` (degrees, converted here) and ``offset``.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> chambers = default_config().robot.chambers.model_copy(update={"angles": [0.0, 90.0, 180.0]})
    >>> chamber_positions(chambers).round(4).tolist()
    [[0.0113, 0.0], [0.0, 0.0113], [-0.0113, 0.0]]
    """
    if chambers.angles is None:
        return chamber_layout(chambers.count, chambers.offset)
    radians = np.deg2rad(np.asarray(chamber_angles(chambers)))
    return chambers.offset * np.column_stack([np.cos(radians), np.sin(radians)])


def section_of(stiffness: Stiffness | None, material: Material,
               layout: Chambers | Shape, *, outer_radius: float | None = None) -> Section:
    """A module's section: given effective values, else derived from the material and the
    layout: the chambers' tubes (:func:`rodsim.tube_bundle`) or the drawn shape
    (:func:`rodsim.chambered_section`, :func:`rodsim.tube_section` for none), at
    ``outer_radius`` (m; default the shape's own, a tapered shape's at its start).

    The chamber layout and area always come from the layout (they turn pressure into chamber
    force and moment). Tubes given by ``angles`` or ``area`` need effective values (the
    bundle is derived for equally spaced round tubes).
    """
    if isinstance(layout, Shape):
        derived = layout.section(material, outer_radius or layout.outer_radius)
        positions, area = derived.chamber_positions, derived.chamber_area
    else:
        if stiffness is None and (layout.angles is not None or layout.area is not None):
            raise UserError("robot.stiffness", None, "effective values beside chambers given "
                            "by area or angles (the tube bundle's are derived for equally "
                            "spaced round tubes)")
        derived = tube_bundle(
            count=layout.count,
            inner_radius=layout.inner_radius,
            outer_radius=layout.outer_radius,
            offset=layout.offset,
            youngs_modulus=material.youngs_modulus,
            poisson_ratio=material.poisson_ratio,
            density=material.density,
        )
        positions = chamber_positions(layout)
        area = derived.chamber_area if layout.area is None else layout.area
    if stiffness is None:
        return derived
    return Section.isotropic(
        bending=stiffness.bending,
        torsion=stiffness.torsion,
        axial=stiffness.axial,
        shear=stiffness.shear,
        linear_density=stiffness.linear_density,
        chamber_positions=positions,
        chamber_area=area,
    )


def module_pieces(config: Config) -> list[range]:
    """The rod modules (0-based) of each module of the config: one each, ``pieces`` of a
    tapered shape's (:class:`pipelines.config.Shape`), in order from the clamp."""
    robot = config.robot
    out, start = [], 0
    for k in range(1, len(robot.modules or [robot]) + 1):
        count = len(_piece_elements(config, k))
        out.append(range(start, start + count))
        start += count
    return out


def _piece_elements(config: Config, module: int) -> list[int]:
    """The elements of each piece of module ``module`` (1-based): all of them in one piece,
    or a tapered shape's ``pieces`` (default one per two elements) as equal as they split."""
    robot = config.robot
    elements = robot.modules[module - 1].elements if robot.modules else robot.elements
    layout = robot.layout(module)
    if not isinstance(layout, Shape) or layout.outer_radius_end is None:
        return [elements]
    pieces = layout.pieces or elements // 2
    return [len(part) for part in np.array_split(np.arange(elements), pieces)]


def _module_rods(config: Config, module: int) -> list[Module]:
    """Module ``module`` (1-based) of the config as rodsim modules: its pieces, each with its
    section (at its middle's radius for a taper), its gains and its share of the mass."""
    robot = config.robot
    spec = robot.modules[module - 1] if robot.modules else None
    length = robot.length if spec is None else spec.length
    stiffness = robot.stiffness if spec is None or spec.stiffness is None else spec.stiffness
    material = (None if spec is None else spec.material) or robot.material
    layout = robot.layout(module)
    counts = np.array(_piece_elements(config, module))
    middles = (np.cumsum(counts) - 0.5 * counts) / counts.sum()
    # a taper's pieces each of the section at their middle (the config checked both ends)
    sections = [section_of(stiffness, material, layout, outer_radius=(
        layout.radius_at(float(f)) if isinstance(layout, Shape) else None)) for f in middles]
    lengths = length * counts / counts.sum()
    mass = robot.mass if spec is None else spec.mass
    if mass is not None:  # the weight shared as the material is (uniform if it has none)
        weights = np.array([s.linear_density for s in sections])
        weights = weights if weights.any() else np.ones(len(sections))
        densities = mass * weights / float(weights @ lengths)
        sections = [dataclasses.replace(s, linear_density=float(d))
                    for s, d in zip(sections, densities, strict=True)]
    gains = dict(bending_gain=_own(spec, "bending_gain", robot.bending_gain),
                 axial_gain=_own(spec, "axial_gain", robot.axial_gain))
    return [Module(float(piece), int(count), dataclasses.replace(section, **gains))
            for piece, count, section in zip(lengths, counts, sections, strict=True)]


def build_rod(config: Config) -> Rod:
    """The robot of ``config`` as a :class:`rodsim.Rod`.

    Modules in series from the clamp (``[[robot.modules]]``, else one module of ``[robot]
    length`` [m] and ``elements``), each with its section: the given ``stiffness`` [N m^2, N],
    else the one derived from the material [Pa] and its shape or its tubes [m]; a tapered
    shape becomes uniform pieces (:func:`module_pieces`); a module's ``mass`` [kg] replaces
    its linear density; the actuation gains its own or the robot's; tendons appended as
    chambers of the modules they pass; the clamp at ``[robot] base_position`` [m] with its
    directors from ``base_direction`` (and ``base_normal``), the laws of ``[robot]``.

    Parameters
    ----------
    config : Config
        A validated study.

    Returns
    -------
    rodsim.Rod

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> rod = build_rod(default_config())
    >>> rod.length, rod.elements, round(float(rod.modules[0].section.bend_twist[0]), 6)
    (0.108, 50, 0.014759)
    """
    robot = config.robot
    modules = tuple(m for k in range(1, len(robot.modules or [robot]) + 1)
                    for m in _module_rods(config, k))
    modules = _with_tendons(modules, robot.actuators or [], _owners(config))
    normal = None if robot.base_normal is None else np.asarray(robot.base_normal)
    return Rod(
        modules=modules,
        base_position=np.asarray(robot.base_position, dtype=float),
        base_directors=frame_from_direction(np.asarray(robot.base_direction), normal),
        constitutive=robot.constitutive,
        actuation=robot.actuation,
    )


def _owners(config: Config) -> np.ndarray:
    """The config module (1-based) each rod module belongs to."""
    return np.concatenate([[k] * len(r) for k, r in enumerate(module_pieces(config), start=1)])


def _with_tendons(modules: tuple[Module, ...], actuators, owners: np.ndarray) -> tuple[Module, ...]:
    """The modules with each tendon's place appended to the chambers of every rod module it
    passes (those of config modules 1 to its anchor's, ``owners``): at its angle, at its
    offset at that rod module's middle."""
    tendons = [a for a in actuators if a.kind == "tendon"]
    if not tendons:
        return modules
    ends = np.cumsum([m.length for m in modules])
    middles = ends - 0.5 * np.array([m.length for m in modules])
    places = [[] for _ in modules]
    for tendon in tendons:
        first, last = tendon.offset[0], tendon.offset[-1]
        passed = np.flatnonzero(owners <= tendon.module)
        anchor = ends[passed[-1]]
        turn = math.radians(tendon.angle)
        for k in passed:
            offset = first + (last - first) * middles[k] / anchor
            places[k].append(offset * np.array([math.cos(turn), math.sin(turn)]))
    return tuple(
        m if not extra else dataclasses.replace(m, section=dataclasses.replace(
            m.section, chamber_positions=np.vstack([m.section.chamber_positions, extra])))
        for m, extra in zip(modules, places, strict=True))


def _tendon_chamber(config: Config, rod: Rod, tendon_index: int, piece: int,
                    owner: int) -> int:
    """The chamber index (0-based) that tendon ``tendon_index`` (among the tendons, in the
    order of ``[[robot.actuators]]``) takes in rod module ``piece`` (0-based) of config
    module ``owner`` (1-based), by :func:`build_rod`."""
    tendons = [a for a in (config.robot.actuators or []) if a.kind == "tendon"]
    before = sum(1 for t in tendons[:tendon_index] if t.module >= owner)
    appended = sum(1 for t in tendons if t.module >= owner)
    return rod.modules[piece].section.chamber_count - appended + before


def _own(spec, key: str, robot_value: float) -> float:
    """A module's own value of ``key`` where it gives one, else the robot's."""
    value = None if spec is None else getattr(spec, key)
    return robot_value if value is None else value


#: A swept chamber quantity: (chamber number from 1, "force" in N or "pressure" in Pa).
ChamberAxis = tuple[int, str]


def load_family(
    config: Config, rod: Rod, *, chambers: Sequence[ChamberAxis | str] = ((1, "force"),)
) -> LoadFamily:
    """The sweep's loads ``base + Fe * (1 N tip load) + sum_k v_k * (unit of chamber k)``.

    ``base`` holds the fixed loads of ``[load]`` and gravity; the tip load acts along
    ``[load] direction``. Each entry of ``chambers`` adds one component acting on that chamber
    of every module of ``[sweep] actuated_modules``: 1 N of chamber force (``"force"``), or
    1 Pa of pressure (``"pressure"``: the force ``p * A`` with each module's own bore area);
    or, an actuator's name, one unit of that actuator as :func:`row_family` has it (1 Pa or
    1 N in its SI unit). The default, chamber 1's force, is the study's ``(Fe, Fc)`` family.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> config = default_config()
    >>> rod = build_rod(config)
    >>> family = load_family(config, rod, chambers=((1, "force"), (2, "pressure")))
    >>> [round(float(f[1]), 9) for f in family.at((0.0, 0.0, 1e5)).chamber_forces]
    [5.026548246]
    """
    base = _fixed_loads(config, rod)
    owners = _owners(config)
    actuated = config.sweep.actuated_modules or [
        k for k in range(1, int(owners[-1]) + 1) if config.robot.chamber_count(k)]
    components = [_tip_load(config)]
    for drive in chambers:
        if isinstance(drive, str):
            components.append(_actuator_unit(config, rod, drive))
            continue
        chamber, kind = drive
        if not actuated:
            raise UserError("sweep", f"chamber {chamber}", "a robot with chambers (none of its "
                            "modules has any: sweep its actuators by name)")
        per_module = []
        for owner, module in zip(owners, rod.modules, strict=True):
            section = module.section
            if owner in actuated and chamber > section.chamber_count:
                raise UserError(
                    "sweep", f"chamber {chamber}", f"chambers 1..{section.chamber_count} of "
                    f"module {owner}"
                )
            unit = np.zeros(chamber)
            if owner in actuated:
                unit[chamber - 1] = _force_per_unit(section, pressure=kind == "pressure")
            per_module.append(unit)
        components.append(Loads(chamber_forces=tuple(per_module)))
    return LoadFamily(tuple(components), base=base)


def _fixed_loads(config: Config, rod: Rod) -> Loads:
    """The loads of every case: ``[load]``'s fixed ones (chamber forces per module of the
    config, on each of its pieces; checked with the config) and gravity."""
    load = config.load
    fixed = load.chamber_forces
    forces = () if fixed is None else tuple(
        np.asarray(fixed[owner - 1], dtype=float) for owner in _owners(config))
    return Loads(
        tip_moment=np.asarray(load.tip_moment),
        gravity=np.asarray(config.robot.gravity),
        distributed_force=np.asarray(load.distributed_force),
        chamber_forces=forces,
    )


def study_family(config: Config, rod: Rod) -> LoadFamily:
    """The robot's loads over the study's axes: Fe, then one column per chamber axis of
    ``[sweep]`` (:func:`load_family`)."""
    return load_family(config, rod, chambers=[a.drive for a in axes_of(config, "chamber")])


def row_family(config: Config, rod: Rod) -> LoadFamily:
    """The loads of a data row: ``base + Fe * (1 N tip load) + sum_j v_j * (unit of actuator
    j)``, the actuators of ``[[robot.actuators]]`` in their order, each on its own chamber of
    its own module: 1 Pa of pressure (the force ``p * A`` with that module's bore area) or
    1 N of chamber force, as its unit is a pressure or N. ``base`` as in :func:`load_family`.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> two = {"modules": [{"length": 0.1, "elements": 10}, {"length": 0.1, "elements": 10}],
    ...        "actuators": [{"name": "p4", "module": 2, "chamber": 1, "unit": "kPa"}]}
    >>> config = parse_config({"robot": two})
    >>> family = row_family(config, build_rod(config))
    >>> [np.round(f, 6).tolist() for f in family.at((0.0, 1e5)).chamber_forces]
    [[0.0, 0.0, 0.0], [5.026548, 0.0, 0.0]]
    """
    actuators = config.robot.actuators or []
    components = [_tip_load(config), *(_actuator_unit(config, rod, a.name) for a in actuators)]
    return LoadFamily(tuple(components), base=_fixed_loads(config, rod))


def _actuator_unit(config: Config, rod: Rod, name: str) -> Loads:
    """One unit of actuator ``name`` on its own chamber of its own module (1 Pa of pressure
    on that module's bore area, or 1 N of chamber force), or of a tendon (a pull of 1 N in
    every module it passes)."""
    actuators = config.robot.actuators or []
    actuator = next(a for a in actuators if a.name == name)
    per_module = [np.zeros(m.section.chamber_count) for m in rod.modules]
    owners = _owners(config)
    if actuator.kind == "tendon":
        tendon = [a.name for a in actuators if a.kind == "tendon"].index(name)
        for k in np.flatnonzero(owners <= actuator.module):
            per_module[k][_tendon_chamber(config, rod, tendon, k, int(owners[k]))] = -1.0
    else:  # on each piece of its module, by that piece's own bore area
        for k in np.flatnonzero(owners == actuator.module):
            per_module[k][actuator.chamber - 1] = _force_per_unit(
                rod.modules[k].section, pressure=is_pressure(actuator.unit))
    return Loads(chamber_forces=tuple(per_module))


def _force_per_unit(section: Section, *, pressure: bool) -> float:
    """The chamber force of one unit of a chamber's value, N: 1 Pa of pressure on its area
    (:func:`chamber_pressure`'s ``p = F / A`` the other way), or 1 N of force."""
    return section.chamber_area if pressure else 1.0


def _tip_load(config: Config) -> Loads:
    """1 N of tip load along ``[load] direction``."""
    direction = np.asarray(config.load.direction)
    return Loads(tip_force=direction / np.linalg.norm(direction))


def solver_settings(config: Config) -> SolverSettings:
    """The ``[solver]`` section as rodsim settings."""
    return SolverSettings(**config.solver.model_dump())


def pressurise(
    rod: Rod,
    family: LoadFamily,
    chamber_values: np.ndarray,
    *,
    settings: SolverSettings,
    grid_shape: tuple[int, ...] | None = None,
) -> Solution:
    """The first half of the loading protocol: the unloaded robot pressurised quasi-statically
    from the straight rod through the chamber states ``chamber_values`` at Fe = 0.

    Parameters
    ----------
    rod : Rod
    family : LoadFamily
        Parameters ``(Fe, chamber values...)``: Fe in N, then one column per chamber axis
        (force in N or pressure in Pa, :func:`load_family`).
    chamber_values : ndarray (m, k)
        The chamber states, one row each.
    settings : SolverSettings
    grid_shape : tuple of int, optional
        When the rows are a whole grid of the chamber axes (C order), its shape: they are
        solved along a snake path through it (each state a neighbour of the last). Otherwise
        in the order given.

    Returns
    -------
    Solution
        One case per row, in the order of the rows.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> config = default_config()
    >>> rod = build_rod(config)
    >>> states = pressurise(rod, load_family(config, rod), np.array([[0.0], [5.0]]),
    ...                     settings=solver_settings(config))
    >>> states.converged.tolist(), np.round(states.tip[:, 0] * 1e3, 2).tolist()   # x, mm
    ([True, True], [0.0, 22.01])
    """
    rows = np.asarray(chamber_values, dtype=float)
    whole = grid_shape is not None and len(rows) == math.prod(grid_shape)
    order = snake_order(grid_shape) if whole else np.arange(len(rows))
    values = np.column_stack([np.zeros(len(rows)), rows[order]])
    path = solve_path(rod, family, values, settings=settings)
    return path[np.argsort(order)]


def load_paths(
    rod: Rod,
    family: LoadFamily,
    chamber_values: np.ndarray,
    tip_loads: np.ndarray | Sequence[np.ndarray],
    starts: Solution,
    *,
    settings: SolverSettings,
    tip_only: bool = False,
) -> list[Solution]:
    """The second half of the loading protocol: at each chamber state, the tip load raised
    from 0 through its Fe values, starting from that state pressurised (:func:`pressurise`).

    Parameters
    ----------
    rod, family
        As for :func:`pressurise`.
    chamber_values : ndarray (m, k)
        The chamber states.
    tip_loads : ndarray or sequence of ndarray
        The Fe values [N] of every path (one array shared by all), or one array per path;
        each in the order they are raised.
    starts : Solution
        The pressurised states, one per chamber state. A state that is not stable (not
        converged, when stability is not checked) is no start: that path begins at the
        unloaded rod.
    settings : SolverSettings
    tip_only : bool
        Keep each case's tip alone (:func:`rodsim.solve_path`).

    Returns
    -------
    list of Solution
        One path per chamber state, one case per Fe value. When every path has the single
        tip load 0 and every start is usable, each path is its pressurised state itself.
    """
    rows = np.asarray(chamber_values, dtype=float)
    shared = isinstance(tip_loads, np.ndarray)
    loads = [np.asarray(tip_loads if shared else tip_loads[j], dtype=float)
             for j in range(len(rows))]
    usable = np.atleast_1d(starts.stable if settings.check_stability else starts.converged)
    if all(f.tolist() == [0.0] for f in loads) and bool(np.all(usable)):
        paths = [starts[j : j + 1] for j in range(len(starts))]
        return [p.tips_only() for p in paths] if tip_only else paths
    return solve_paths(
        rod,
        family,
        [np.column_stack([f, np.tile(row, (len(f), 1))]) for f, row in zip(loads, rows,
                                                                         strict=True)],
        settings=settings,
        starts=[starts[j] if usable[j] else None for j in range(len(starts))],
        tip_only=tip_only,
    )


def protocol_tip(config: Config, tip_load: float, chamber_force: float) -> Solution:
    """The robot of ``config`` at tip load ``tip_load`` and chamber-1 force ``chamber_force``
    [N], reached by the loading protocol on its own (pressurised to ``chamber_force``, then
    loaded to ``tip_load``): a path of one case.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> case = protocol_tip(default_config(), 3.0, 5.0)
    >>> bool(case.converged[0]), np.round(case.tip[0] * 1e3, 2).tolist()   # mm
    (True, [10.74, 0.0, -109.03])
    """
    rod = build_rod(config)
    family = load_family(config, rod)
    settings = solver_settings(config)
    rows = np.array([[float(chamber_force)]])
    starts = pressurise(rod, family, rows, settings=settings)
    return load_paths(rod, family, rows, np.array([float(tip_load)]), starts,
                      settings=settings)[0]


Forward = Callable[[float, float], float]


def rod_forward(config: Config) -> Forward:
    """The rod solver's tip x as ``forward(Fe, Fc)`` [m] for a resolved config.

    Built exactly as ``softreach sweep`` builds its cases (:func:`build_rod`,
    :func:`load_family`, the config's solver settings).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> forward = rod_forward(default_config())
    >>> forward(0.0, 0.0)   # the straight rod hangs from the origin
    0.0
    """
    rod = build_rod(config)
    return solver_forward(rod, load_family(config, rod), settings=solver_settings(config))


def rest_tip_x(config: Config) -> float:
    """Tip x of the straight, unloaded robot of ``config`` [m]: ``x = rest_tip_x + ux``.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> rest_tip_x(default_config())
    0.0
    """
    return float(build_rod(config).rest_tip[0])


def solver_forward(
    rod: Rod, family: LoadFamily, *, settings: SolverSettings | None = None
) -> Forward:
    """The rod solver's tip x as ``forward(Fe, Fc)`` [m] for a rod and a two-parameter family.

    The load case is ``family.at((Fe, Fc))`` (e.g. a 1 N tip force along the load direction
    and a 1 N force in chamber 1). Each solve starts from the previous converged equilibrium
    (the inverse's Fc values are close together), so each costs a few Newton iterations.

    Raises
    ------
    RuntimeError
        If the rod solver does not converge at the requested case.

    Examples
    --------
    >>> from rodsim import LoadFamily, Loads, Module, Rod, Section
    >>> section = Section.isotropic(bending=0.015, torsion=0.01, axial=180.0, shear=48.0,
    ...                             linear_density=0.4)
    >>> rod = Rod((Module(0.1, 20, section),))
    >>> family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]),
    ...                      Loads(tip_moment=[0.0, -0.015, 0.0])))
    >>> forward = solver_forward(rod, family)
    >>> round(forward(0.0, 1.0), 6)     # an arc of curvature 1 1/m: x = (1 - cos(0.1)) / 1
    0.004996
    """
    state: dict[str, Solution] = {}

    def forward(Fe: float, Fc: float) -> float:
        case = solve_path(
            rod,
            family,
            np.array([[float(Fe), float(Fc)]]),
            settings=settings,
            start=state.get("last"),
        )[0]
        if not case.converged:
            raise RuntimeError(
                f"rod solver did not converge at Fe = {Fe:g} N, Fc = {Fc:g} N ({case.message})"
            )
        state["last"] = case
        return float(case.tip[0])

    return forward
