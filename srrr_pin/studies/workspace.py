"""Workspace maps (paper Fig. 8): the natural frequencies over a grid of platform positions.

The feet stay where the named pose put them and the platform keeps its
orientation; its centre o moves over a grid of x, y on the plane z (the paper:
x, y in -0.1:0.1:0.01 on z = 0.35 m for ``paper1``, z = 0.40546 m for ``paper2``).

Unreachable grid points are an error: when a grid point is out of reach the whole
grid is checked by the inverse kinematics, and the first unreachable point is
named with its limb, together with how many points are out of reach.  A map is never
returned with holes (choose a smaller grid or another plane z).

By default the poses are solved by the fast path (:mod:`srrr_pin.studies.fastpath`),
visited as a serpentine so that each pose warm-starts the next; ``exact=True``
solves each pose with the full model (:func:`srrr_pin.core.modal.compute_modes`).

Output (:func:`write_map`): ``map.csv`` with columns ``x,y,z,f1_hz,...,fN_hz`` (m,
Hz; rows with x major, then y, both ascending) and one picture per mode,
``f1.png``, ``f2.png``, ...

The hybrid robot (a model with an arm): the arm keeps the model file's configuration
q while the platform moves; the fast path is checked against the exact one with the
arm (``tests/studies/test_fastpath.py``).  ``quantity='tool_compliance_z'`` maps the
tool frame's static compliance along its own z axis (m/N, the (3, 3) entry of
:func:`~srrr_pin.arm.hybrid.tool_compliance`), from a sparse LU of the full model's K at
every pose (no fast path: a static solution is exact and cheap): ``map.csv`` with
columns ``x,y,z,tool_compliance_z_m_per_n`` and ``tool_compliance_z.png``.
"""

from __future__ import annotations

import csv
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.kinematics import inverse_kinematics, named_pose
from ..errors import PoseError, SrrrPinError

#: The paper's planes of Fig. 8 (m).
DEFAULT_Z = {"paper1": 0.35, "paper2": 0.40546}
#: The paper's grid of Fig. 8: x, y in -0.1:0.1:0.01 (m).
DEFAULT_XY_RANGE = "-0.1:0.1:0.01"
#: Grid values are rounded to this many decimals (m), so that -0.1 + 10 * 0.01 is 0.
GRID_DECIMALS = 12
#: What a map shows: the natural frequencies, or the hybrid robot's tool compliance along the tool's z.
QUANTITIES = ("frequencies", "tool_compliance_z")
#: map.csv column and picture name of the tool compliance map.
TOOL_COLUMN = "tool_compliance_z_m_per_n"


class WorkspaceError(SrrrPinError):
    """A bad grid (range, plane) or a grid point out of reach."""


def parse_range(text: str, name: str = "xy_range") -> np.ndarray:
    """Grid values of ``'MIN:MAX:STEP'`` (m), MIN and MAX included.

    Raises
    ------
    WorkspaceError
        Not three numbers, non-finite values, STEP <= 0, MAX < MIN, or MAX - MIN not a
        whole number of steps.
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise WorkspaceError(f"{name} must be MIN:MAX:STEP (m), got {text!r}")
    try:
        lo, hi, step = (float(p) for p in parts)
    except ValueError:
        raise WorkspaceError(f"{name} must be three numbers MIN:MAX:STEP (m), got {text!r}") from None
    if not all(math.isfinite(v) for v in (lo, hi, step)):
        raise WorkspaceError(f"{name} values must be finite, got {text!r}")
    if step <= 0:
        raise WorkspaceError(f"{name} STEP must be positive, got {step!r}")
    if hi < lo:
        raise WorkspaceError(f"{name} MAX must not be below MIN, got {text!r}")
    count = (hi - lo) / step
    steps = round(count)
    if abs(count - steps) > 1e-9 * max(1.0, abs(count)):
        raise WorkspaceError(f"{name}: MAX - MIN = {hi - lo:g} is not a whole number of steps of {step:g}")
    if steps + 1 > 10_000:
        raise WorkspaceError(f"{name}: {steps + 1} values per axis is too many (at most 10000)")
    return np.round(lo + step * np.arange(steps + 1), GRID_DECIMALS) + 0.0  # + 0.0: no -0.0


def grid_poses(base, xs, ys, z: float) -> list:
    """Poses with the feet and orientation of ``base`` and o at every (x, y, z), x major."""
    if not math.isfinite(z):
        raise WorkspaceError(f"z must be finite, got {z!r}")
    return [base.moved((float(x), float(y), float(z)), f"x{x:+.4f}_y{y:+.4f}") for x in xs for y in ys]


def check_reachable(poses, parameters=None) -> None:
    """Every pose through the inverse kinematics; raise on the first unreachable one, with the count.

    Raises
    ------
    WorkspaceError
        Names the first unreachable grid point (its o) and limb, and how many are.
    """
    first, bad = None, 0
    for pose in poses:
        try:
            inverse_kinematics(pose, parameters)
        except PoseError as exc:
            bad += 1
            first = first or (pose, exc)
    if first is not None:
        pose, exc = first
        x, y, z = pose.position
        raise WorkspaceError(f"grid point o = ({x:.4g}, {y:.4g}, {z:.4g}) m is unreachable: {exc}; "
                             f"{bad} of {len(poses)} grid points are out of reach (no map is written with holes: "
                             "choose a smaller grid or another plane z)")


def serpentine(nx: int, ny: int) -> np.ndarray:
    """Indices (x major) of an nx x ny grid visited row by row, every other row backwards."""
    idx = np.arange(nx * ny).reshape(nx, ny)
    idx[1::2] = idx[1::2, ::-1]
    return idx.ravel()


@dataclass
class WorkspaceMap:
    """Natural frequencies over a grid.

    Attributes
    ----------
    pose : str
        The named pose whose feet and orientation are kept.
    xs, ys : ndarray, shape (nx,), (ny,)
        Grid of o (m).
    z : float
        Plane of o (m).
    freq_hz : ndarray, shape (nx, ny, n_modes)
    method : str
        ``'fast'`` or ``'exact'``.
    seconds : float
        Wall time of the solution (kinematics included).
    quantity : {'frequencies', 'tool_compliance_z'}
    tool_compliance_z : ndarray, shape (nx, ny), or None
        The tool frame's static compliance along its z (m/N) (``quantity='tool_compliance_z'``;
        ``freq_hz`` then has no modes).
    """

    pose: str
    xs: np.ndarray
    ys: np.ndarray
    z: float
    freq_hz: np.ndarray
    method: str
    seconds: float
    quantity: str = "frequencies"
    tool_compliance_z: np.ndarray | None = None

    @property
    def n_modes(self) -> int:
        return self.freq_hz.shape[2]


def compute_map(model, pose: str = "paper1", xs=None, ys=None, z: float | None = None, n_modes: int = 6,
                exact: bool = False, rod_modes: int | None = None, progress: bool = False,
                quantity: str = "frequencies") -> WorkspaceMap:
    """The workspace map of ``model`` around the named pose ``pose``.

    Parameters
    ----------
    model : Model
    pose : {'paper1', 'paper2'}
    xs, ys : array_like, optional
        Grid of o (m); default the paper's -0.1:0.1:0.01.
    z : float, optional
        Plane of o (m); default :data:`DEFAULT_Z`.
    n_modes : int
    exact : bool
        Solve every pose with the full model instead of the fast path.
    rod_modes : int, optional
        Fast path: fixed-interface modes per rod (default
        :data:`srrr_pin.studies.fastpath.DEFAULT_ROD_MODES`).
    progress : bool
        Show a progress bar (tqdm, on stderr).
    quantity : {'frequencies', 'tool_compliance_z'}
        ``'tool_compliance_z'``: the hybrid robot's tool compliance along the tool's z (m/N),
        from the full model at every pose (``exact``, ``rod_modes`` and ``n_modes`` unused).

    Raises
    ------
    WorkspaceError
        Bad grid or an unreachable grid point; a tool compliance map of a model without an arm.
    """
    from .fastpath import DEFAULT_ROD_MODES, FastSolver

    if quantity not in QUANTITIES:
        raise WorkspaceError(f"quantity must be one of {list(QUANTITIES)}, got {quantity!r}")
    if quantity == "tool_compliance_z" and getattr(model, "arm", None) is None:
        raise WorkspaceError("quantity tool_compliance_z: the model has no arm; give a model file with an 'arm' "
                             "object (--model)")

    base = named_pose(pose, model.parameters)
    xs = parse_range(DEFAULT_XY_RANGE) if xs is None else np.asarray(xs, dtype=float)
    ys = xs if ys is None else np.asarray(ys, dtype=float)
    z = DEFAULT_Z[pose] if z is None else float(z)
    if not 1 <= n_modes <= model.n_dof:
        raise WorkspaceError(f"n_modes must lie in 1..{model.n_dof}, got {n_modes}")
    rod_modes = DEFAULT_ROD_MODES if rod_modes is None else rod_modes
    if isinstance(rod_modes, bool) or not isinstance(rod_modes, (int, np.integer)) or rod_modes < 0:
        raise WorkspaceError(f"rod_modes must be an integer >= 0, got {rod_modes!r}")
    poses = grid_poses(base, xs, ys, z)
    order = serpentine(len(xs), len(ys))
    ordered = [poses[i] for i in order]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(poses), desc=f"map {pose}", unit="pose", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        if quantity == "tool_compliance_z":
            from ..arm.hybrid import tool_compliance
            from ..core.model import set_pose

            data = model.createData()
            values = np.empty((len(poses), 1))
            for i, p in enumerate(ordered):
                set_pose(model, data, p)
                values[i, 0] = tool_compliance(model, data)[2, 2]
                if bar is not None:
                    bar.update(1)
        elif exact:
            from ..core.modal import compute_modes
            from ..core.model import set_pose

            data = model.createData()
            values = np.empty((len(poses), n_modes))
            for i, p in enumerate(ordered):
                set_pose(model, data, p)
                values[i] = compute_modes(model, data, n_modes)[0]
                if bar is not None:
                    bar.update(1)
        else:
            solver = FastSolver(model, n_modes, int(rod_modes))
            values = solver.frequencies(ordered, chunk=64, progress=None if bar is None else bar.update)
    except PoseError:
        if bar is not None:
            bar.close()
        check_reachable(poses, model.parameters)  # names the first unreachable point and counts them
        raise
    seconds = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    freq = np.empty_like(values)
    freq[order] = values
    if quantity == "tool_compliance_z":
        return WorkspaceMap(pose, xs, ys, z, np.empty((len(xs), len(ys), 0)), "exact", seconds, quantity,
                            freq[:, 0].reshape(len(xs), len(ys)))
    return WorkspaceMap(pose, xs, ys, z, freq.reshape(len(xs), len(ys), n_modes),
                        "exact" if exact else "fast", seconds)


def _columns(wmap: WorkspaceMap):
    """(names, values (nx, ny, k)) of the map's value columns."""
    if wmap.quantity == "tool_compliance_z":
        return [TOOL_COLUMN], wmap.tool_compliance_z[:, :, None]
    return [f"f{k + 1}_hz" for k in range(wmap.n_modes)], wmap.freq_hz


def write_map_csv(path, wmap: WorkspaceMap) -> Path:
    """``x,y,z,f1_hz,...,fN_hz`` (or ``x,y,z,tool_compliance_z_m_per_n``), x major then y, both ascending."""
    path = Path(path)
    names, values = _columns(wmap)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x", "y", "z", *names])
        for i, x in enumerate(wmap.xs):
            for j, y in enumerate(wmap.ys):
                w.writerow([repr(float(x)), repr(float(y)), repr(float(wmap.z)),
                            *(repr(float(f)) for f in values[i, j])])
    return path


def read_map_csv(path) -> WorkspaceMap:
    """A map written by :func:`write_map_csv` (``pose`` unknown: ``''``)."""
    from ..io.tables import read_table

    path = Path(path)
    with path.open() as fh:
        header = fh.readline().strip().split(",")
    table = read_table(path, header)
    rows = np.array([[table.number(i, c) for c in header] for i in range(len(table))])
    xs, ys = np.unique(rows[:, 0]), np.unique(rows[:, 1])
    if len(xs) * len(ys) != len(rows):
        raise WorkspaceError(f"{path}: not a full grid ({len(rows)} rows for {len(xs)} x {len(ys)})")
    return WorkspaceMap("", xs, ys, float(rows[0, 2]), rows[:, 3:].reshape(len(xs), len(ys), -1), "", 0.0)


def plot_mode(wmap: WorkspaceMap, mode: int, ax=None, title: str | None = None):
    """f_mode (Hz) over the grid, one cell per grid point, on ``ax`` (a new figure if None). Returns the figure.

    ``title`` replaces the default (pose, mode, plane and range).  ``mode`` 0 of a tool
    compliance map draws the compliance (m/N).
    """
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(5.6, 4.4))
        fig.subplots_adjust(left=0.14, right=0.98, bottom=0.12, top=0.92)
        ax = fig.subplots()
    fig = ax.figure
    tool = wmap.quantity == "tool_compliance_z"
    F = wmap.tool_compliance_z if tool else wmap.freq_hz[:, :, mode - 1]
    label = "tool compliance along z (m/N)" if tool else f"f{mode} (Hz)"
    dx = wmap.xs[1] - wmap.xs[0] if len(wmap.xs) > 1 else 0.01
    dy = wmap.ys[1] - wmap.ys[0] if len(wmap.ys) > 1 else 0.01
    extent = (wmap.xs[0] - dx / 2, wmap.xs[-1] + dx / 2, wmap.ys[0] - dy / 2, wmap.ys[-1] + dy / 2)
    image = ax.imshow(F.T, origin="lower", extent=extent, cmap="viridis", interpolation="nearest", aspect="equal")
    fig.colorbar(image, ax=ax, label=label)
    ax.set_xlabel("x of o (m)")
    ax.set_ylabel("y of o (m)")
    if title is None and tool:
        title = (f"{wmap.pose + ': ' if wmap.pose else ''}tool compliance along z, z = {wmap.z:g} m "
                 f"({F.min():.3e}..{F.max():.3e} m/N)")
    elif title is None:
        title = (f"{wmap.pose + ': ' if wmap.pose else ''}f{mode}, z = {wmap.z:g} m "
                 f"({F.min():.2f}..{F.max():.2f} Hz)")
    ax.set_title(title, fontsize=9)
    return fig


#: What a map writes into its folder (:func:`~srrr_pin.io.outputs.check_output_folder`).
OUTPUTS = ("map.csv", "f*.png", "tool_compliance_z.png")


def write_map(out_dir, wmap: WorkspaceMap) -> list:
    """``out_dir/map.csv`` and ``out_dir/f1.png``, ...: the paths written.

    The folder is replaced whole (:func:`~srrr_pin.io.outputs.atomic_folder`): it holds the old
    map or the new one, never a mix.
    """
    from ..io.outputs import atomic_folder

    out = Path(out_dir)
    tool = wmap.quantity == "tool_compliance_z"
    modes = [0] if tool else list(range(1, wmap.n_modes + 1))
    pictures = ["tool_compliance_z.png"] if tool else [f"f{mode}.png" for mode in modes]
    with atomic_folder(out) as tmp:
        write_map_csv(tmp / "map.csv", wmap)
        for mode, name in zip(modes, pictures):
            fig = plot_mode(wmap, mode)
            fig.savefig(tmp / name, dpi=110)
    return [out / n for n in ["map.csv", *pictures]]


def workspace_map(model, out, pose: str = "paper1", xy_range: str = DEFAULT_XY_RANGE, z: float | None = None,
                  n_modes: int = 6, exact: bool = False, rod_modes: int | None = None,
                  quantity: str = "frequencies", progress: bool = False, force: bool = False) -> tuple:
    """The map of ``model`` over the grid ``xy_range`` (x and y alike, ``MIN:MAX:STEP``) around the named pose
    ``pose`` (:func:`compute_map`), written to the folder ``out`` (:func:`write_map`): what ``srrr-pin map``
    does, its checks made before the work.

    Returns
    -------
    wmap : WorkspaceMap
    paths : list of Path
        ``map.csv`` and the pictures.

    Raises
    ------
    SrrrPinError
        ``out`` that cannot take the map (:func:`~srrr_pin.io.outputs.check_output_folder`).
    WorkspaceError
        A bad range, a plane ``z`` that is not finite, ``n_modes`` out of range, ``rod_modes`` below 0, a
        tool compliance map of a model without an arm; the errors of :func:`compute_map`.
    """
    from ..io.outputs import check_output_folder
    from .fastpath import DEFAULT_ROD_MODES

    check_output_folder(out, OUTPUTS, force=force)
    xs = parse_range(xy_range, "--xy-range")
    if z is not None and not math.isfinite(z):
        raise WorkspaceError(f"--z must be finite, got {z!r}")
    if not 1 <= n_modes <= model.n_dof:
        raise WorkspaceError(f"--modes must lie in 1..{model.n_dof}, got {n_modes}")
    rod_modes = DEFAULT_ROD_MODES if rod_modes is None else rod_modes
    if rod_modes < 0:
        raise WorkspaceError(f"--rod-modes must be an integer >= 0, got {rod_modes!r}")
    if quantity == "tool_compliance_z" and model.arm is None:
        raise WorkspaceError("--quantity tool_compliance_z: the model has no arm; give a model file with an 'arm' "
                             "object (--model)")
    wmap = compute_map(model, pose, xs, xs, DEFAULT_Z[pose] if z is None else z, n_modes, exact=exact,
                       rod_modes=rod_modes, progress=progress, quantity=quantity)
    return wmap, write_map(out, wmap)
