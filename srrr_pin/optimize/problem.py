"""The optimisation's specification (``srrr-pin optimize SPEC.json``): read, checked, resolved; and the total mass.

SPEC.json (docs/optimisation.md)::

    {"base": {"elements_per_rod": 4},
     "poses": "poses.csv",
     "variables": {"rod_outer_diameter": [0.05, 0.09], "rod_inner_diameter": [0.03, 0.085]},
     "constraints": {"mass_max_kg": 12.0, "wall_min_m": 0.002, "f_min_hz": 30.0},
     "objective": "max_min_f1"}

* ``base``: a model file's content (:func:`srrr_pin.io.model_file.model_from_dict`), default the stated robot.
* ``poses``: a pose file (relative to SPEC.json's folder, :func:`srrr_pin.io.poses.read_poses`), a list of
  named poses (``["paper1", "paper2"]``), or a workspace grid as ``srrr-pin sweep`` takes it
  (``{"grid": {"pose": "paper1", "xy_range": "-0.1:0.1:0.05", "z": 0.35}}``, :func:`grid_poses_of`).
* ``variables``: name -> ``[lo, hi]``, names as a model file names its numbers
  (:mod:`srrr_pin.optimize.variables`), each differentiable (:func:`~srrr_pin.optimize.derivatives.check_variable`).
* ``base.arm.robot``: a name of :data:`~srrr_pin.arm.loader.ARMS`, or a URDF path; a relative path is found
  beside SPEC.json (:func:`~srrr_pin.arm.loader.rebase_robot`), as ``srrr-pin sweep`` finds it.
* ``constraints``: ``mass_max_kg`` (the total mass, :func:`total_mass`), ``wall_min_m`` (the tube's wall
  ``(outer - inner) / 2``), optional ``f_min_hz`` (f1 at every pose at least this), optional
  ``tool_compliance_max_m_per_n`` (a model with an arm: the tool compliance along z at every pose at most this;
  its variables must leave the tool map alone, as for :data:`COMPLIANCE`).
* ``objective``: ``max_min_f1`` or ``max_min_fK`` (K an integer >= 1): the K-th frequency's worst case over the
  poses, maximised; or ``min_max_tool_compliance`` (a model with an arm): the tool frame's static compliance along
  its z (m/N, what ``srrr-pin map --quantity tool_compliance_z`` maps), its worst case over the poses minimised.

Every error is a :class:`SpecError` naming the key, raised by :func:`load_problem` before any solve.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import SrrrPinError

SPEC_KEYS = ("base", "poses", "variables", "constraints", "objective")
CONSTRAINT_KEYS = ("mass_max_kg", "wall_min_m", "f_min_hz", "tool_compliance_max_m_per_n")
#: The constraint on the tool compliance along z at every pose (m/N).
COMPLIANCE_MAX = "tool_compliance_max_m_per_n"
_OBJECTIVE = re.compile(r"max_min_f(?P<k>[1-9]\d*)")
#: The hybrid's objective: the worst tool compliance along the tool's z over the poses, minimised.
COMPLIANCE = "min_max_tool_compliance"


class SpecError(SrrrPinError):
    """A bad optimisation specification (names the key)."""


@dataclass(frozen=True)
class Problem:
    """A checked optimisation problem, plain data (it travels to Dask workers).

    Attributes
    ----------
    base : dict
        The model file's content.
    poses : tuple of Pose
    variables : tuple of str
    lower, upper : tuple of float
        The boxes (SI).
    mass_max_kg, wall_min_m : float
    f_min_hz : float or None
    mode : int
        The objective's mode, 1-based (``max_min_f1``: 1).
    arm_mass_kg : float
        The arm's links' mass (0 without an arm); no variable changes it.
    source : str
        Names the spec in messages.
    compliance : bool
        The objective is :data:`COMPLIANCE` (``mode`` is then 1, for ``f_min_hz``).
    tool_compliance_max_m_per_n : float or None
        The constraint :data:`COMPLIANCE_MAX` (m/N), None without it.
    """

    base: dict
    poses: tuple
    variables: tuple
    lower: tuple
    upper: tuple
    mass_max_kg: float
    wall_min_m: float
    f_min_hz: float | None
    mode: int
    arm_mass_kg: float = 0.0
    source: str = "spec"
    compliance: bool = False
    tool_compliance_max_m_per_n: float | None = None

    @property
    def needs_compliance(self) -> bool:
        """The tool compliance is computed at every pose: the objective or the constraint asks for it."""
        return self.compliance or self.tool_compliance_max_m_per_n is not None

    @property
    def objective(self) -> str:
        return COMPLIANCE if self.compliance else f"max_min_f{self.mode}"

    def design(self, x) -> dict:
        """The model file at variable values ``x`` (SI)."""
        from .variables import with_value

        obj = self.base
        for name, value in zip(self.variables, x):
            obj = with_value(obj, name, float(value))
        return obj

    def stated(self) -> list:
        """The base's values of the variables."""
        from .variables import variable_value

        return [variable_value(self.base, v) for v in self.variables]

    def mass(self, x) -> float:
        """The total mass (kg) at ``x`` (:func:`total_mass`)."""
        return total_mass(self.design(x), self.arm_mass_kg)

    def wall(self, x) -> float | None:
        """The tube's wall (outer - inner) / 2 (m) at ``x``, None where neither diameter is a variable."""
        if "rod_outer_diameter" not in self.variables and "rod_inner_diameter" not in self.variables:
            return None
        from .variables import variable_value

        obj = self.design(x)
        return 0.5 * (variable_value(obj, "rod_outer_diameter") - variable_value(obj, "rod_inner_diameter"))


def total_mass(obj: dict, arm_mass_kg: float = 0.0) -> float:
    """The robot's total mass (kg) of the model file ``obj``: the platform, the 12 rods, the effects' masses.

    The effects' masses: a ``joint_mass`` m at each of its joints (one per limb it names), a ``payload`` m, a
    ``point_mass`` m.  ``arm_mass_kg`` (the arm's links, :func:`arm_mass`) is added as given: no variable
    changes it.  No model is built: the parameters and the effects' records only.
    """
    from ..core.effects import JointMass, Payload, PointMass, effect_from_dict
    from ..core.parameters import LIMBS, ROD_NAMES, parameters_from_dict

    p = parameters_from_dict(obj.get("parameters", {}), "parameters")
    mass = p.platform_mass + len(LIMBS) * sum(p.rod_mass(rod) for rod in ROD_NAMES)
    for i, e in enumerate(obj.get("effects", [])):
        effect = effect_from_dict(e, f"effects[{i}]")
        if isinstance(effect, JointMass):
            mass += effect.m * len(effect.limbs())
        elif isinstance(effect, (Payload, PointMass)):
            mass += effect.m
    return float(mass + arm_mass_kg)


def arm_mass(model) -> float:
    """The mass (kg) of the arm's links (:attr:`~srrr_pin.arm.loader.ArmModel.mass`), 0 without an arm."""
    return 0.0 if model.arm is None else model.arm.mass


def grid_poses_of(poses: dict, parameters, where: str, check_reach: bool = True) -> list:
    """The poses of a workspace grid ``{"grid": {"pose": ..., "z": ..., "xy_range": ...}}``, as ``srrr-pin sweep``
    and ``srrr-pin map`` take it: checked by the sweep's own parser (:func:`srrr_pin.studies.sweep.expand`), then
    o at every (x, y) of ``xy_range`` (x and y alike) on the plane z (default the named pose's paper plane), the
    feet and orientation of the named pose, x major; every point checked by the inverse kinematics.

    Raises
    ------
    SpecError
        A key other than ``grid``, a bad grid (the sweep's message), an unreachable grid point.
    """
    from ..core.kinematics import named_pose
    from ..studies.sweep import expand
    from ..studies.workspace import DEFAULT_Z, check_reachable, grid_poses, parse_range

    if set(poses) != {"grid"}:
        raise SpecError(f"{where}: a workspace grid is an object with the one key 'grid', got keys {sorted(poses)}")
    try:
        _, settings = expand({"grid": poses["grid"]}, where)
        g = settings["grid"]
        xs = parse_range(g["xy_range"], "grid.xy_range")
        out = grid_poses(named_pose(g["pose"], parameters), xs, xs, DEFAULT_Z[g["pose"]] if g["z"] is None else g["z"])
        if check_reach:
            check_reachable(out, parameters)
    except SrrrPinError as exc:
        raise SpecError(str(exc) if str(exc).startswith(where) else f"{where}: grid: {exc}") from None
    return out


def _number(value, where: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f"{where}: must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise SpecError(f"{where}: must be positive, got {value!r}")
    return float(value)


def load_problem(path) -> Problem:
    """Read and check SPEC.json (the pose file relative to its folder): every error before any solve."""
    from ..io.tables import read_json

    path = Path(path)
    spec = read_json(path, SpecError)
    return problem_from_dict(spec, path.parent, str(path))


def problem_from_dict(spec, folder=".", source: str = "spec") -> Problem:
    """A :class:`Problem` from the SPEC object; ``folder`` is where a relative pose file or URDF lies.

    Raises
    ------
    SpecError
        Naming the key: an unknown or missing key, an unknown or non-differentiable variable, a box with
        lo >= hi or outside what the model takes, a constraint that is no positive number, an unknown
        objective, a missing or bad pose file, an unknown named pose, a mode beyond the model's, an unknown arm;
        the tool compliance (objective or constraint) without an arm or with a variable that moves the tool.
    """
    from ..core.kinematics import named_pose
    from ..io.model_file import model_from_dict
    from ..io.poses import read_poses
    from .derivatives import check_variable
    from .variables import parse_variable, variable_value, with_value

    if not isinstance(spec, dict):
        raise SpecError(f"{source}: must be a JSON object with keys {list(SPEC_KEYS)}")
    unknown = sorted(set(spec) - set(SPEC_KEYS))
    if unknown:
        raise SpecError(f"{source}: unknown key(s) {unknown}; allowed: {list(SPEC_KEYS)}")
    missing = [k for k in ("poses", "variables", "constraints", "objective") if k not in spec]
    if missing:
        raise SpecError(f"{source}: {missing[0]}: missing (give {', '.join(missing)})")
    # objective
    objective = spec["objective"]
    compliance = objective == COMPLIANCE
    m = _OBJECTIVE.fullmatch(objective) if isinstance(objective, str) else None
    if m is None and not compliance:
        raise SpecError(f"{source}: objective: unknown objective {objective!r}; give max_min_f1, max_min_fK "
                        f"(K an integer >= 1, e.g. max_min_f2) or {COMPLIANCE}")
    mode = 1 if compliance else int(m["k"])
    # base
    base = spec.get("base", {})
    if not isinstance(base, dict):
        raise SpecError(f"{source}: base: must be a model file's object")
    base = copy.deepcopy(base)
    from ..arm.loader import rebase_robot

    rebase_robot(base.get("arm"), folder, f"{source}: base.arm", SpecError)
    try:
        model = model_from_dict(base, f"{source}: base")
    except SrrrPinError as exc:
        raise SpecError(str(exc)) from None
    if compliance and model.arm is None:
        raise SpecError(f"{source}: objective: {COMPLIANCE} needs a model with an arm (give base.arm)")
    if mode > model.n_dof:
        raise SpecError(f"{source}: objective: {objective} asks for mode {mode}, the model has {model.n_dof}")
    # constraints
    constraints = spec["constraints"]
    if not isinstance(constraints, dict):
        raise SpecError(f"{source}: constraints: must be an object with keys {list(CONSTRAINT_KEYS)}")
    bad = sorted(set(constraints) - set(CONSTRAINT_KEYS))
    if bad:
        raise SpecError(f"{source}: constraints: unknown key(s) {bad}; allowed: {list(CONSTRAINT_KEYS)}")
    for key in ("mass_max_kg", "wall_min_m"):
        if key not in constraints:
            raise SpecError(f"{source}: constraints.{key}: missing")
    mass_max = _number(constraints["mass_max_kg"], f"{source}: constraints.mass_max_kg", positive=True)
    wall_min = _number(constraints["wall_min_m"], f"{source}: constraints.wall_min_m")
    if wall_min < 0:
        raise SpecError(f"{source}: constraints.wall_min_m: must be >= 0, got {wall_min!r}")
    f_min = constraints.get("f_min_hz")
    if f_min is not None:
        f_min = _number(f_min, f"{source}: constraints.f_min_hz", positive=True)
    c_max = constraints.get(COMPLIANCE_MAX)
    if c_max is not None:
        c_max = _number(c_max, f"{source}: constraints.{COMPLIANCE_MAX}", positive=True)
        if model.arm is None:
            raise SpecError(f"{source}: constraints.{COMPLIANCE_MAX}: the tool compliance needs a model with an arm "
                            "(give base.arm)")
    # variables
    variables = spec["variables"]
    if not isinstance(variables, dict) or not variables:
        raise SpecError(f"{source}: variables: must be a non-empty object name -> [lo, hi]")
    names, lower, upper = [], [], []
    for name, box in variables.items():
        where = f"{source}: variables.{name}"
        try:
            v = parse_variable(name)
            check_variable(model, v)
            variable_value(base, v)
        except ValueError as exc:
            raise SpecError(f"{where}: {exc}") from None
        if not isinstance(box, list) or len(box) != 2:
            raise SpecError(f"{where}: must be [lo, hi], got {box!r}")
        lo, hi = (_number(b, where) for b in box)
        if not lo < hi:
            raise SpecError(f"{where}: lo must be below hi, got [{lo!r}, {hi!r}]")
        # a bound beyond what the model takes (a negative stiffness, a Poisson ratio of 0.5); the diameters'
        # bounds are checked below, the wall constraint keeps the tube valid inside their box
        if v.key not in ("rod_outer_diameter", "rod_inner_diameter"):
            for end in (lo, hi):
                try:
                    model_from_dict(with_value(base, v, end), where)
                except SrrrPinError as exc:
                    raise SpecError(f"{where}: the bound {end!r} is outside what the model takes ({exc})") from None
        names.append(name)
        lower.append(lo)
        upper.append(hi)
    for name in ("rod_outer_diameter", "rod_inner_diameter"):
        if name in names and min(lower[names.index(name)], upper[names.index(name)]) < 0:
            raise SpecError(f"{source}: variables.{name}: a diameter must be >= 0")
    diameters = {"rod_outer_diameter", "rod_inner_diameter"} & set(names)
    if diameters and wall_min <= 0:
        raise SpecError(f"{source}: constraints.wall_min_m: must be positive where a diameter is a variable "
                        "(it keeps the inner diameter below the outer)")
    # poses
    poses = spec["poses"]
    if isinstance(poses, str):
        file = Path(poses)
        file = file if file.is_absolute() else Path(folder) / file
        if not file.is_file():
            raise SpecError(f"{source}: poses: pose file {file} not found")
        try:
            pose_list = read_poses(file, model.parameters, check_reach="L_" not in "".join(names))
        except SrrrPinError as exc:
            raise SpecError(f"{source}: poses: {exc}") from None
    elif isinstance(poses, list) and poses and all(isinstance(p, str) for p in poses):
        try:
            pose_list = [named_pose(p, model.parameters) for p in poses]
        except SrrrPinError as exc:
            raise SpecError(f"{source}: poses: {exc}") from None
        if len(set(poses)) != len(poses):
            raise SpecError(f"{source}: poses: a named pose is given twice")
    elif isinstance(poses, dict):
        pose_list = grid_poses_of(poses, model.parameters, f"{source}: poses", check_reach="L_" not in "".join(names))
    else:
        raise SpecError(f"{source}: poses: give a pose file (relative to SPEC.json's folder), a list of named "
                        f"poses or a workspace grid ({{\"grid\": {{\"pose\": \"paper1\", \"xy_range\": ...}}}}), "
                        f"got {poses!r}")
    if compliance or c_max is not None:
        asker = COMPLIANCE if compliance else f"constraints.{COMPLIANCE_MAX}"
        for name in names:
            _check_tool_map_fixed(base, model, name, pose_list[0], f"{source}: variables.{name}", asker)
    return Problem(base, tuple(pose_list), tuple(names), tuple(lower), tuple(upper), mass_max, wall_min, f_min,
                   mode, arm_mass(model), source, compliance, c_max)


def _check_tool_map_fixed(base: dict, model, name: str, pose, where: str, asker: str = COMPLIANCE) -> None:
    """Refuse, for :data:`COMPLIANCE` or :data:`COMPLIANCE_MAX` (``asker`` names it in the message), a variable
    that moves the tool map G (the arm's mount, a length): the compliance's gradient -u^T (dK/dx) u holds G fixed.
    Checked at ``pose``: G of the base and of the base with the variable 1e-3 (relative) away must agree to
    1e-12."""
    import warnings

    import numpy as np

    from ..arm.hybrid import tool_map
    from ..core.model import set_pose
    from ..io.model_file import model_from_dict
    from .variables import variable_value, with_value

    value = variable_value(base, name)
    step = 1e-3 * abs(value) if value else 1e-6
    maps = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for m in (model, model_from_dict(with_value(base, name, value + step), where)):
            data = m.createData()
            set_pose(m, data, pose)
            maps.append(tool_map(m, data).toarray())
    if not np.allclose(maps[0], maps[1], rtol=0.0, atol=1e-12 * max(1.0, np.abs(maps[0]).max())):
        raise SpecError(f"{where}: moves the tool map (the tool's place on the robot); {asker} takes only "
                        "variables that change the stiffness (a diameter, E, an effect's stiffness, ...)")
