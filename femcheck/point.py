"""One-call nonlinear solve of a femcheck mesh at one load point.

``solve_point(mesh, geometry, material, tip_force=(0, 0, -Fe), chamber_pressures=(p1, 0, 0))``
builds (or reuses) a :class:`FEMProblem`, follows the load from the previous point (or from the
unloaded state) with the load-stepping Newton method of :mod:`femcheck.solver` and returns a
:class:`PointResult`. Chamber loads are pressures [Pa]; turning a chamber force into a pressure
is the caller's business.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from femcheck.assembly import Cylinder, Discretization, curve_to_cylinders, facets_on_cylinder
from femcheck.geometry import ClosedTube, ModuleGeometry, SolidCylinder
from femcheck.material import (
    HoopReinforcement,
    Material,
    MaterialSet,
    as_material_set,
    neo_hookean,
)
from femcheck.pressure import FacetSet
from femcheck.solver import (
    LinearSolver,
    ProgressCallback,
    SolverSettings,
    Status,
    make_linear_solver,
    newton_path,
)
from femcheck.winding import FibreWinding, WindingMembrane

__all__ = ["ChamberMeasure", "FEMProblem", "Loads", "PointResult", "module_materials",
           "solve_point", "surface_cylinders"]


def surface_cylinders(geometry) -> list[Cylinder]:
    """Exact cylindrical surfaces of a geometry whose P2 mid-edge nodes are curved onto them.

    Parameters
    ----------
    geometry : ModuleGeometry or SolidCylinder or ClosedTube or None
        Lengths in m; ``None`` gives no cylinder.

    Returns
    -------
    list of Cylinder
        Chamber bores, tube outer walls, ring outer walls and plate rims for a module; the
        outer surface for a solid cylinder; bore and outer surface for a closed tube.

    Examples
    --------
    >>> from femcheck.geometry import SolidCylinder
    >>> surface_cylinders(SolidCylinder(radius=0.01, length=0.1))
    [Cylinder(cx=0.0, cy=0.0, radius=0.01)]
    """
    if geometry is None:
        return []
    if isinstance(geometry, SolidCylinder):
        return [Cylinder(0.0, 0.0, geometry.radius)]
    if isinstance(geometry, ClosedTube):
        return [Cylinder(0.0, 0.0, geometry.inner_radius),
                Cylinder(0.0, 0.0, geometry.outer_radius)]
    if isinstance(geometry, ModuleGeometry):
        out = [Cylinder(0.0, 0.0, geometry.cap_radius)]
        for cx, cy in geometry.chamber_centres:
            out.append(Cylinder(float(cx), float(cy), geometry.inner_radius))
            out.append(Cylinder(float(cx), float(cy), geometry.outer_radius))
            if geometry.rings_per_gap > 0:
                out.append(Cylinder(float(cx), float(cy),
                                    geometry.outer_radius + geometry.ring_thickness))
        return out
    raise TypeError(f"unknown geometry type {type(geometry).__name__}")


def module_materials(geometry, youngs_modulus: float, poisson_ratio: float, *,
                     density: float, hoop_modulus: float | None,
                     silicone: Material | None = None,
                     winding: Mapping[str, float] | None = None) -> MaterialSet:
    """Silicone everywhere, rings with the geometry's own modulus (Neo-Hookean), and the
    reinforcement: a fibre winding on the tubes' outer walls and/or smeared hoop fibres.

    A pressurised chamber needs its reinforcement (see ``docs/femcheck.md``): the winding is
    the as-built one; the smeared hoop fibres (``hoop_modulus``) are a simplification kept for
    comparison.

    Parameters
    ----------
    geometry : ModuleGeometry or SolidCylinder or ClosedTube
        Rings are given ``ring_youngs_modulus`` / ``ring_poissons_ratio`` when it has rings.
    youngs_modulus, poisson_ratio : float
        Silicone E [Pa] and ν [-] (ignored when ``silicone`` is given).
    density : float
        Silicone density [kg/m^3].
    silicone : Material, optional
        Silicone law (e.g. a Yeoh fit) overriding E and ν.
    hoop_modulus : float or None
        Smeared hoop fibres of this small-strain modulus [Pa] in the tube walls along the whole
        chamber (through the links and caps too), see
        :class:`~femcheck.material.HoopReinforcement`; ``None`` or 0 leaves them out. Ignored
        for a geometry without chambers.
    winding : mapping, optional
        The designer's winding parameters, the fields of
        :class:`~femcheck.winding.FibreWinding` but its placement (``angle`` [rad], ``pitch``
        [m], ``fibre_diameter`` [m], ``fibre_modulus`` [Pa], ``toe_strain`` [-]); it is wound
        on every tube's outer wall (radius ``outer_radius``). ``None`` leaves it out.

    Raises
    ------
    ValueError
        A winding on a module with link plates not built with ``wall_through_links``.

    Returns
    -------
    MaterialSet

    Examples
    --------
    >>> from femcheck.geometry import ClosedTube
    >>> tube = ClosedTube(inner_radius=0.004, outer_radius=0.0075, length=0.1,
    ...                   cap_thickness=0.004)
    >>> materials = module_materials(tube, 1.0e6, 0.45, density=0.0, hoop_modulus=2.0e7)
    >>> materials.reinforcement.modulus, materials.reinforcement.centres
    (20000000.0, ((0.0, 0.0),))
    """
    base = silicone or neo_hookean(youngs_modulus, poisson_ratio, density=density,
                                     name="silicone")
    rings = {}
    if isinstance(geometry, ModuleGeometry) and geometry.rings_per_gap > 0:
        rings["rings"] = neo_hookean(geometry.ring_youngs_modulus, geometry.ring_poissons_ratio,
                                     density=density, name="rings")
    fibres = None
    centres: tuple[tuple[float, float], ...] = ()
    if isinstance(geometry, ModuleGeometry):
        centres = geometry.chamber_centres
    elif isinstance(geometry, ClosedTube):
        centres = ((0.0, 0.0),)
    if hoop_modulus and centres:
        fibres = HoopReinforcement(modulus=hoop_modulus, centres=centres,
                                   inner_radius=geometry.inner_radius,
                                   outer_radius=geometry.outer_radius)
    wound = None
    if (winding is not None and isinstance(geometry, ModuleGeometry)
            and geometry.link_position_fractions and not geometry.wall_through_links):
        raise ValueError("a winding continues through the link plates: build the geometry "
                         "with wall_through_links=True")
    if winding is not None and centres:
        wound = FibreWinding(**winding, centres=centres, radius=geometry.outer_radius)
    return MaterialSet(default=base, by_subdomain=rings, reinforcement=fibres, winding=wound)


@dataclass(frozen=True)
class Loads:
    """External loads of one point; linear paths between two of them are followed.

    Attributes
    ----------
    tip_force : numpy.ndarray
        Total tip force on the full body (3,) [N], spread uniformly over the tip face.
    pressures : dict[str, float]
        Chamber boundary name to follower pressure [Pa].
    gravity : numpy.ndarray
        Gravitational acceleration (3,) [m/s^2] acting on ``density``.
    """

    tip_force: np.ndarray
    pressures: dict[str, float]
    gravity: np.ndarray

    @staticmethod
    def zero(names: Sequence[str]) -> Loads:
        """No load on the given chambers.

        Parameters
        ----------
        names : sequence of str
            Chamber boundary names.

        Returns
        -------
        Loads
            Zero tip force [N], pressures [Pa] and gravity [m/s^2].

        Examples
        --------
        >>> Loads.zero(["chamber_1"]).pressures
        {'chamber_1': 0.0}
        """
        return Loads(np.zeros(3), dict.fromkeys(names, 0.0), np.zeros(3))

    def blend(self, other: Loads, lam: float) -> Loads:
        """The loads ``self + lam (other - self)`` on the linear path to ``other``.

        Parameters
        ----------
        other : Loads
            End of the path.
        lam : float
            Path fraction [-].

        Returns
        -------
        Loads

        Examples
        --------
        >>> zero = Loads.zero(["chamber_1"])
        >>> full = Loads(np.array([0.0, 0.0, -6.0]), {"chamber_1": 2.0e5}, np.zeros(3))
        >>> half = zero.blend(full, 0.5)
        >>> half.tip_force.tolist(), half.pressures
        ([0.0, 0.0, -3.0], {'chamber_1': 100000.0})
        """
        names = set(self.pressures) | set(other.pressures)
        return Loads(
            self.tip_force + lam * (other.tip_force - self.tip_force),
            {n: self.pressures.get(n, 0.0)
             + lam * (other.pressures.get(n, 0.0) - self.pressures.get(n, 0.0)) for n in names},
            self.gravity + lam * (other.gravity - self.gravity),
        )


@dataclass(frozen=True)
class ChamberMeasure:
    """How a pressurised chamber deformed (see :meth:`FEMProblem.chamber_measures`).

    Attributes
    ----------
    volume_ratio : float
        Deformed over reference chamber volume [-].
    end_force : numpy.ndarray
        Resultant of the pressure on the face closing the chamber at its free end, full body
        (3,) [N]: the axial push the chamber really exerts, ``p`` times the deformed face area
        (``p pi r_i^2`` before deformation).
    """

    volume_ratio: float
    end_force: np.ndarray


class FEMProblem:
    """Everything about a mesh that does not change between load points.

    Parameters
    ----------
    mesh : skfem.MeshTet
        First-order mesh with boundaries ``clamp``, ``tip`` (and optionally ``chamber_k``,
        ``symmetry``) and optional subdomains.
    geometry : ModuleGeometry or SolidCylinder or ClosedTube or None
        Used to curve the P2 nodes onto the exact cylinders and to check mirrored chambers.
    material : Material or MaterialSet
        Constitutive law(s), required (no default material).
    linear_solver : {"auto", "pardiso", "superlu"}
        Sparse direct solver; ``"auto"``: PARDISO where MKL loads, else SuperLU (see
        :func:`~femcheck.solver.make_linear_solver`; ``solver.name`` says which).
    curve : bool
        Move boundary mid-edge nodes onto the geometry's cylinders.
    fixed : mapping of str to sequence of int, optional
        Boundary name to the displacement components held at zero. Default: all three on
        ``clamp``, plus ``u_y`` on ``symmetry`` when the mesh has that boundary.

    Attributes
    ----------
    half : bool
        True when the mesh has a ``symmetry`` boundary (u_y = 0 there, loads halved).
    """

    def __init__(self, mesh, geometry, material: Material | MaterialSet, *,
                 linear_solver: str = "auto", curve: bool = True,
                 fixed: Mapping[str, Sequence[int]] | None = None) -> None:
        t0 = time.perf_counter()
        self.mesh, self.geometry = mesh, geometry
        self.materials = as_material_set(material)
        boundaries = mesh.boundaries or {}
        if "tip" not in boundaries:
            raise KeyError(f"mesh has no boundary 'tip' (has {sorted(boundaries)})")
        self.half = "symmetry" in boundaries
        if fixed is None:
            fixed = {"clamp": (0, 1, 2)}
            if self.half:
                fixed["symmetry"] = (1,)
        self.disc = Discretization(mesh, dict(fixed), self.materials.reference_shear_modulus)
        self.curved_nodes = curve_to_cylinders(self.disc, surface_cylinders(geometry)) if curve \
            else 0
        self.constants = self.materials.element_constants(mesh)
        self.winding: WindingMembrane | None = None
        if self.materials.winding is not None:
            wound = np.concatenate([facets_on_cylinder(mesh, c, interior=True)
                                    for c in self.materials.winding.cylinders()])
            self.winding = WindingMembrane(self.disc, self.materials.winding, wound)
        self.chambers = {name: FacetSet(self.disc, np.asarray(f))
                         for name, f in sorted(boundaries.items()) if name.startswith("chamber_")}
        self.tip = FacetSet(self.disc, np.asarray(boundaries["tip"]))
        self.tip_weights = self.tip.area_weights()
        self.tip_area = float(self.tip_weights.sum())
        self.tip_centre = self.tip_weights @ self.disc.X / self.tip_area
        if self.half:
            self.tip_centre[1] = 0.0
        self.full_tip_area = 2.0 * self.tip_area if self.half else self.tip_area
        free = ~self.disc.fixed
        self._tip_unit = [np.zeros(self.disc.n_dofs) for _ in range(3)]
        for c in range(3):
            self._tip_unit[c][3 * np.arange(self.disc.n_nodes) + c] = (
                self.tip_weights / self.full_tip_area)
        self._tip_unit = [v[free] for v in self._tip_unit]
        self._gravity_unit = [
            self.disc.body_force_vector(self.constants[:, 4], np.eye(3)[c])[free] for c in range(3)
        ]
        self.K = self.disc.new_matrix()
        self.solver: LinearSolver = make_linear_solver(linear_solver)
        self.setup_time = time.perf_counter() - t0

    @property
    def n_dofs(self) -> int:
        """Number of free unknowns (displacement and pressure)."""
        return self.disc.n_free

    def make_loads(self, tip_force=(0.0, 0.0, 0.0), chamber_pressures=None,
                   gravity=None) -> Loads:
        """Validated :class:`Loads` for this mesh.

        Parameters
        ----------
        tip_force : sequence of float
            Total tip force (3,) [N].
        chamber_pressures : sequence or mapping, optional
            Pressures [Pa], either ``(p1, p2, ...)`` for ``chamber_1, chamber_2, ...`` or a mapping.
        gravity : sequence of float, optional
            Acceleration (3,) [m/s^2], e.g. ``(0, 0, -9.81)``.

        Returns
        -------
        Loads

        Raises
        ------
        ValueError
            Loads a half model cannot carry, or a loaded chamber missing from the mesh.
        """
        pressures: dict[str, float] = {}
        given = chamber_pressures
        if given is not None:
            if not isinstance(given, Mapping):
                given = {f"chamber_{k + 1}": v for k, v in enumerate(given)}
            pressures = {name: float(v) for name, v in given.items()}
        tip = np.asarray(tip_force, dtype=float).reshape(3)
        g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float).reshape(3)
        if self.half and (tip[1] != 0.0 or g[1] != 0.0):
            raise ValueError("a half model (symmetry plane y = 0) cannot carry a y load")
        in_mesh = {}
        for name, p in pressures.items():
            if name in self.chambers:
                in_mesh[name] = p
            elif p != 0.0:
                self._check_mirrored(name, p, pressures)
        for name in self.chambers:
            in_mesh.setdefault(name, 0.0)
        return Loads(tip, in_mesh, g)

    def _check_mirrored(self, name: str, p: float, pressures: dict[str, float]) -> None:
        bores = {b.name: b for b in self.geometry.chamber_bores()} if self.geometry else {}
        if not self.half or name not in bores:
            raise ValueError(f"pressure given for {name!r}, which is not a boundary of the mesh")
        b = bores[name]
        for other in bores.values():
            if (other.name in self.chambers and abs(other.centre_x - b.centre_x) < 1e-9
                    and abs(other.centre_y + b.centre_y) < 1e-9):
                if pressures.get(other.name, 0.0) != p:
                    raise ValueError(f"half model: {name} must carry the pressure of its mirror "
                                     f"{other.name}")
                return
        raise ValueError(f"half model: {name!r} has no mirror chamber in the mesh")

    def evaluate(self, x: np.ndarray, loads: Loads, want_tangent: bool = True):
        """Residual, tangent, smallest det F and external-load norm at state x.

        Parameters
        ----------
        x : numpy.ndarray
            Free unknowns.
        loads : Loads
            Loads at which to evaluate.
        want_tangent : bool
            Assemble the tangent.

        Returns
        -------
        tuple
            ``(R [N], K (CSR, shared buffer), min det F, ||f_ext|| [N])``.
        """
        u, q = self.disc.split(x)
        self.K.data[:] = 0.0
        R = np.zeros(self.disc.n_free)
        min_j = self.disc.assemble(u, q, self.constants, self.K, R, want_tangent=want_tangent)
        if self.winding is not None:
            self.winding.assemble(u, self.K, R, want_tangent=want_tangent)
        ext = np.zeros(self.disc.n_free)
        for name, facets in self.chambers.items():
            facets.assemble_follower(u, loads.pressures.get(name, 0.0), self.K, ext,
                                     want_tangent=want_tangent)
        for c in range(3):
            if loads.tip_force[c] != 0.0:
                ext -= loads.tip_force[c] * self._tip_unit[c]
            if loads.gravity[c] != 0.0:
                ext -= loads.gravity[c] * self._gravity_unit[c]
        R += ext
        return R, self.K, min_j, float(np.linalg.norm(ext))

    def chamber_measures(self, x: np.ndarray, loads: Loads) -> dict[str, ChamberMeasure]:
        """Volume and end-face force of every chamber in the state ``x`` (full body).

        The volume enclosed by a chamber's wetted surface is ``-1/3 ∮ x · n da`` (``n`` out of
        the solid); the symmetry plane y = 0 closing a cut chamber adds nothing (``x · n = y =
        0`` there), so the ratio is exact for a half model too. The end-face force is the
        resultant ``-p ∫ n da`` of the pressure on the face closing the bore at its free end,
        mirrored to the full body when the half model cuts the chamber.

        Parameters
        ----------
        x : numpy.ndarray
            Free unknowns (a result's ``state``).
        loads : Loads
            The loads of that state (the pressures).

        Returns
        -------
        dict of str to ChamberMeasure
            By chamber boundary name; empty without a geometry that names its bores.
        """
        u, _ = self.disc.split(x)
        bores = {b.name: b for b in self.geometry.chamber_bores()} if self.geometry else {}
        out = {}
        for name, facets in self.chambers.items():
            if name not in bores:
                continue
            bore = bores[name]
            ref_vectors, def_vectors = facets.area_vectors(), facets.area_vectors(u)
            X = self.disc.X[facets.nodes]
            volume_ref = -np.einsum("fai,fai->", X, ref_vectors) / 3.0
            volume_def = -np.einsum("fai,fai->", X + u[facets.nodes], def_vectors) / 3.0
            z = X[:, :3, 2].mean(axis=1)
            end = np.abs(z - bore.z_bottom) < 1e-9 * max(1.0, abs(bore.z_bottom))
            pressure = loads.pressures.get(name, 0.0)
            force = -pressure * def_vectors[end].sum(axis=(0, 1))
            if self.half and abs(bore.centre_y) < 1e-12:
                force = np.array([2.0 * force[0], 0.0, 2.0 * force[2]])
            out[name] = ChamberMeasure(volume_ratio=float(volume_def / volume_ref),
                                       end_force=force)
        return out

    def tip_displacement(self, x: np.ndarray) -> np.ndarray:
        """Area-weighted mean displacement of the tip face (its centre) [m], shape (3,).

        Parameters
        ----------
        x : numpy.ndarray
            Free unknowns (a result's ``state``).

        Returns
        -------
        numpy.ndarray
            (3,) [m]; ``u_y`` is 0 in a half model.
        """
        u, _ = self.disc.split(x)
        out = self.tip_weights @ u / self.tip_area
        if self.half:
            out[1] = 0.0
        return out


@dataclass
class PointResult:
    """Outcome of :func:`solve_point` (SI units).

    Attributes
    ----------
    tip_displacement : numpy.ndarray
        Displacement of the tip-face centre (area-weighted mean over the face) (3,) [m].
    tip_position : numpy.ndarray
        Reference tip centre plus that displacement (3,) [m].
    dofs : int
        Free unknowns.
    newton_iterations : int
        Linear solves along the path (rejected steps included).
    load_steps : int
        Accepted load steps.
    wall_time : float
        Wall time of this call [s] (set-up included when the problem was built here).
    status : Status
        How the path ended; :attr:`Status.CONVERGED` only at full load.
    detail : str
        Where and why the last load step failed ("" when converged).
    load_fraction : float
        Fraction of the path from the previous point (or from zero) reached [-]; kept when
        the point stops short.
    residual_norm : float
        Final residual norm [N].
    assembly_time_per_iteration, solve_time_per_iteration : float
        Mean times [s].
    setup_time : float
        Problem construction (pattern, curving) [s]; 0 when reused.
    displacement : numpy.ndarray
        Vertex displacements (n_vertices, 3) [m].
    principal_stretch : numpy.ndarray
        Per element, descending (n_elements, 3) [-].
    cauchy_stress : numpy.ndarray
        Per element (n_elements, 3, 3) [Pa].
    von_mises : numpy.ndarray
        Per element [Pa].
    J : numpy.ndarray
        Per-element mean det F [-].
    loads : Loads
        The loads reached (full target only when converged).
    chambers : dict of str to ChamberMeasure
        Per chamber: volume ratio and end-face force at the state reached.
    state : numpy.ndarray
        Free unknowns (for warm starts).
    problem : FEMProblem
        The problem (reused by a warm start).
    """

    tip_displacement: np.ndarray
    tip_position: np.ndarray
    dofs: int
    newton_iterations: int
    load_steps: int
    wall_time: float
    status: Status
    detail: str
    load_fraction: float
    residual_norm: float
    assembly_time_per_iteration: float
    solve_time_per_iteration: float
    setup_time: float
    displacement: np.ndarray
    principal_stretch: np.ndarray
    cauchy_stress: np.ndarray
    von_mises: np.ndarray
    J: np.ndarray
    loads: Loads
    chambers: dict[str, ChamberMeasure]
    state: np.ndarray = field(repr=False)
    problem: FEMProblem = field(repr=False)

    @property
    def converged(self) -> bool:
        """True when the full load was reached (``status`` is ``CONVERGED``)."""
        return self.status is Status.CONVERGED

    @property
    def reason(self) -> str:
        """Why the point stopped short: the status message and the detail ("" if converged)."""
        if self.converged:
            return ""
        return f"{self.status.message} ({self.detail})" if self.detail else self.status.message

    def to_meshio(self):
        """First-order mesh in the reference configuration with displacement, stretch and
        stress fields (ParaView's Warp By Vector on ``displacement`` shows the deformed module).

        Returns
        -------
        meshio.Mesh
            Points at the undeformed positions [m]; point data ``displacement`` [m]; cell data
            ``max_principal_stretch``, ``principal_stretch``, ``von_mises`` [Pa], ``J``.
        """
        import meshio  # needed only to export, not to solve

        mesh = self.problem.mesh
        return meshio.Mesh(
            mesh.p.T.copy(),
            [("tetra", mesh.t.T)],
            point_data={"displacement": self.displacement},
            cell_data={
                "max_principal_stretch": [self.principal_stretch[:, 0]],
                "principal_stretch": [self.principal_stretch],
                "von_mises": [self.von_mises],
                "J": [self.J],
            },
        )


class _Loading:
    """The load path ``start + lam (target - start)`` as a system for :func:`newton_path`."""

    def __init__(self, problem: FEMProblem, start: Loads, target: Loads) -> None:
        self.problem, self.start, self.target = problem, start, target

    def evaluate(self, x, lam, want_tangent=True):
        return self.problem.evaluate(x, self.start.blend(self.target, lam), want_tangent)


def _path_start(problem: FEMProblem, previous: PointResult | None,
                start_state: np.ndarray | None, start_loads: Loads | None
                ) -> tuple[Loads, np.ndarray]:
    """The loads and the state a point's path starts from: the given ones, the previous
    result's on the same problem, else zero."""
    if start_state is not None and start_loads is not None:
        x0 = np.asarray(start_state, dtype=float)
        if x0.shape != (problem.n_dofs,):
            raise ValueError(f"start_state has shape {x0.shape}, the problem {problem.n_dofs} "
                             "free unknowns")
        return start_loads, x0
    if previous is not None and previous.problem is problem:
        return previous.loads, previous.state
    return Loads.zero(list(problem.chambers)), np.zeros(problem.n_dofs)


def solve_point(mesh=None, geometry=None, material: Material | MaterialSet | None = None, *,
                tip_force=(0.0, 0.0, 0.0), chamber_pressures=None,
                gravity=None, previous: PointResult | None = None,
                problem: FEMProblem | None = None, settings: SolverSettings | None = None,
                linear_solver: str = "auto", start_state: np.ndarray | None = None,
                start_loads: Loads | None = None,
                progress: ProgressCallback | None = None) -> PointResult:
    """Solve the nonlinear static problem at one load point.

    Parameters
    ----------
    mesh : skfem.MeshTet, optional
        First-order mesh (see :class:`FEMProblem`); not needed when ``problem`` or ``previous``
        is given.
    geometry : ModuleGeometry or SolidCylinder or ClosedTube, optional
        Geometry the mesh was built from (curving, chamber radii).
    material : Material or MaterialSet, optional
        Constitutive law(s); required when the problem is built here.
    tip_force : sequence of float
        Total tip force (3,) [N], e.g. ``(0, 0, -Fe)``.
    chamber_pressures : sequence or mapping, optional
        Follower pressures [Pa] of ``chamber_1, chamber_2, ...``.
    gravity : sequence of float, optional
        (3,) [m/s^2]; acts on each material's density.
    previous : PointResult, optional
        Converged or partial result on the same problem: its state and loads start the path.
    start_state, start_loads : numpy.ndarray and Loads, optional
        The ``state`` and ``loads`` of an earlier result on this problem (e.g. kept by the
        caller between runs), given together instead of ``previous``: the path starts there
        exactly as it would from that result.
    problem : FEMProblem, optional
        Reuse a built problem.
    settings : SolverSettings, optional
        Tolerances and step control; default ``SolverSettings()``.
    linear_solver : {"auto", "pardiso", "superlu"}
        Used when the problem is built here.
    progress : callable, optional
        Called with a :class:`~femcheck.solver.NewtonProgress` after every Newton iteration.

    Returns
    -------
    PointResult

    Raises
    ------
    ValueError
        ``start_state`` without ``start_loads`` (or the reverse), with ``previous``, or of the
        wrong length.
    """
    t0 = time.perf_counter()
    if (start_state is None) != (start_loads is None):
        raise ValueError("give start_state and start_loads together")
    if start_state is not None and previous is not None:
        raise ValueError("give either previous or start_state and start_loads")
    setup = 0.0
    if problem is None and previous is not None:
        problem = previous.problem
    if problem is None:
        if mesh is None:
            raise ValueError("give a mesh, a problem or a previous result")
        if material is None:
            raise ValueError("give the material with the mesh")
        problem = FEMProblem(mesh, geometry, material, linear_solver=linear_solver)
        setup = problem.setup_time
    target = problem.make_loads(tip_force, chamber_pressures, gravity)
    start, x0 = _path_start(problem, previous, start_state, start_loads)
    path = newton_path(_Loading(problem, start, target), x0, problem.solver, settings=settings,
                       progress=progress)
    reached = start.blend(target, path.load_fraction)
    u, q = problem.disc.split(path.x)
    fields = problem.disc.element_fields(u, q, problem.constants)
    tip_u = problem.tip_displacement(path.x)
    return PointResult(
        tip_displacement=tip_u,
        tip_position=problem.tip_centre + tip_u,
        dofs=problem.n_dofs,
        newton_iterations=path.newton_iterations,
        load_steps=path.load_steps,
        wall_time=time.perf_counter() - t0,
        status=path.status,
        detail=path.detail,
        load_fraction=path.load_fraction,
        residual_norm=path.residual_norm,
        assembly_time_per_iteration=path.assembly_time / max(path.assemblies, 1),
        solve_time_per_iteration=path.solve_time / max(path.solves, 1),
        setup_time=setup,
        displacement=u[: problem.disc.n_vertices].copy(),
        principal_stretch=fields["principal_stretch"],
        cauchy_stress=fields["cauchy_stress"],
        von_mises=fields["von_mises"],
        J=fields["J"],
        loads=reached,
        chambers=problem.chamber_measures(path.x, reached),
        state=path.x,
        problem=problem,
    )
