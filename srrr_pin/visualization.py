"""Mode shapes made visible: meshcat animations, as a self-contained HTML page or live in a server.

Every drawn point moves by ``A sin(2 pi t / T) u`` where ``u`` is its modal
displacement, as FE post-processors animate modes:

* each rod is a chain of short tube segments between points along the rod,
  displaced through the beam shape functions
  (:func:`srrr_pin.interpolation.rod_displacements`), not straight lines between nodes;
* the platform moves with its rigid-body field ``d + theta x r`` (the ``X_o`` block,
  :func:`srrr_pin.interpolation.platform_displacements`), drawn exactly: a rotation by
  ``atan|theta|`` about ``theta`` with a stretch of ``sqrt(1 + |theta|^2)`` normal to it,
  so that the rods stay attached to its corners at any amplitude;
* the feet stay where the model keeps them (fixed, unless a ``foot_compliance`` effect
  lets them move);
* the undeformed robot is drawn from the generated URDF through Pinocchio's
  ``MeshcatVisualizer`` (translucent), on the wall plane z = 0 (meshcat's grid).

The amplitude ``A`` makes the largest displacement of any drawn point
``DEFAULT_FRACTION`` (10 %) of the robot's size (the largest extent of its joints)
times ``scale``.  Every mode is shown with the same display period
``DISPLAY_PERIOD_S`` whatever its frequency.

Several modes go into one page: each is a node ``modes/mode K (F Hz)`` of the scene,
the first listed is visible, the others hidden; switch them with the visibility
boxes under *Open Controls > Scene > meshcat > modes*.  The page also reads its URL
fragment: ``page.html#mode=2`` shows mode 2 only, ``#t=0.5`` stops the animation
at 0.5 s of its period (``#mode=2&t=0.5`` both), which makes still frames
reproducible (:func:`render_png`).
"""

from __future__ import annotations

import base64
import contextlib
import io
import math
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass
from html import escape
from pathlib import Path

import numpy as np

from .errors import SrrrPinError
from .parameters import JOINT_NAMES, LIMBS, ROD_NAMES

#: Seconds of one drawn oscillation (every mode, whatever its frequency).
DISPLAY_PERIOD_S = 2.0
#: Keyframes per period; three.js interpolates linearly between them.
KEYFRAMES_PER_PERIOD = 24
#: Largest drawn displacement as a fraction of the robot's size (times ``scale``).
DEFAULT_FRACTION = 0.10
#: Target length (m) of one drawn tube segment along a rod.
SEGMENT_LENGTH = 0.035
#: Direction (world axes) from the origin to the camera, which looks at the origin.
CAMERA_DIRECTION = (0.6, -0.8, 0.55)
#: Camera distance from the origin over the robot's radius (largest distance of a joint from the origin).
CAMERA_DISTANCE = 2.4

ROD_COLOR = 0xD9822B
JOINT_COLOR = 0x4A4A4A
PLATFORM_COLOR = 0x4C72B0
FOOT_COLOR = 0x222222
GHOST_RGBA = (0.75, 0.75, 0.8, 0.3)
WALL_COLOR = 0xBBBBBB

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
)


@dataclass(frozen=True)
class ModeMotion:
    """The drawn motion of one mode, already scaled to the display amplitude.

    Attributes
    ----------
    number : int
        Mode number, 1-based, in ascending frequency.
    freq_hz : float
    amplitude : float
        Factor A applied to the mass-normalised mode (m per unit modal coordinate).
    rod_points : dict
        ``(limb, rod) -> ndarray (p, 3)``: undeformed world points along the rod (m).
    rod_displacements : dict
        ``(limb, rod) -> ndarray (p, 3)``: their displacement at the peak of the
        oscillation, ``A u`` (m).
    platform_translation : ndarray, shape (3,)
        Peak displacement of o, ``A d`` (m).
    platform_rotation : ndarray, shape (3,)
        Peak rotation vector of the platform, ``A theta`` (rad).
    """

    number: int
    freq_hz: float
    amplitude: float
    rod_points: dict
    rod_displacements: dict
    platform_translation: np.ndarray
    platform_rotation: np.ndarray

    @property
    def label(self) -> str:
        """Scene node name, e.g. ``'mode 1 (41.60 Hz)'``."""
        return f"mode {self.number} ({self.freq_hz:.2f} Hz)"

    @property
    def peak_displacement(self) -> float:
        """Largest drawn displacement (m)."""
        return max(float(np.linalg.norm(u, axis=1).max()) for u in self.rod_displacements.values())


# --------------------------------------------------------------------------------------------
# pure geometry


def robot_size(geometry) -> float:
    """Largest extent (m) of the bounding box of the robot's joints A, B, C, D."""
    return float(np.ptp(np.asarray(geometry.points).reshape(-1, 3), axis=0).max())


def rod_samples(model, segment_length: float = SEGMENT_LENGTH) -> dict:
    """Positions s in [0, 1] along each rod where the drawn tube bends.

    Uniform, with segments of about ``segment_length`` (at least two per rod).

    Returns
    -------
    dict
        ``(limb, rod) -> ndarray (p,)``.
    """
    out = {}
    for key, r in model.rods.items():
        n = max(2, math.ceil(r.length / segment_length - 1e-9))
        out[key] = np.linspace(0.0, 1.0, n + 1)
    return out


def rotation_between(a, b) -> np.ndarray:
    """The smallest rotation taking direction ``a`` to direction ``b``; shape (3, 3).

    ``a`` and ``b`` must not point in opposite directions.
    """
    a = np.asarray(a, dtype=float) / np.linalg.norm(a)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(a @ b)
    if c <= -1.0 + 1e-12:
        raise ValueError("rotation_between: directions are opposite")
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the unit ``axis``; shape (3, 3)."""
    n = np.asarray(axis, dtype=float)
    nx = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return np.eye(3) + math.sin(angle) * nx + (1.0 - math.cos(angle)) * nx @ nx


def segment_transform(p0, p1, rest_rotation) -> tuple:
    """Placement of a unit tube segment (meshcat cylinder, axis y, height 1) from ``p0`` to ``p1``.

    Parameters
    ----------
    p0, p1 : array_like, shape (3,)
        Segment ends (m).
    rest_rotation : ndarray, shape (3, 3)
        Rotation of the undeformed segment (its y column along the rod).

    Returns
    -------
    matrix : ndarray, shape (4, 4)
        Rotation and translation (to the midpoint), no scale.
    length : float
        |p1 - p0| (m): the scale to apply along the segment's y axis.
    """
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    chord = p1 - p0
    length = float(np.linalg.norm(chord))
    T = np.eye(4)
    T[:3, :3] = rotation_between(rest_rotation[:, 1], chord) @ rest_rotation
    T[:3, 3] = 0.5 * (p0 + p1)
    return T, length


def platform_frame(rotation_vector) -> np.ndarray:
    """A fixed rotation Q whose third column is the direction of ``rotation_vector`` (identity if zero)."""
    theta = np.asarray(rotation_vector, dtype=float)
    norm = float(np.linalg.norm(theta))
    if norm < 1e-12:
        return np.eye(3)
    n = theta / norm
    trial = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(trial, n)
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(n, e1), n])


def platform_motion(rotation_vector, Q) -> tuple:
    """The linear map ``I + [theta]x`` as rotation times stretch in the frame Q of theta.

    ``I + [theta]x = R (Q diag(k, k, 1) Q^T)`` with ``R`` the rotation by
    ``atan|theta|`` about theta and ``k = sqrt(1 + |theta|^2)``.

    Returns
    -------
    rotation : ndarray, shape (3, 3)
        ``R Q``: the rotation of the platform's outer scene node.
    scale : ndarray, shape (3,)
        ``(k, k, 1)``: the stretch of that node in its own axes.
    """
    theta = np.asarray(rotation_vector, dtype=float)
    n = Q[:, 2]
    t = float(theta @ n)  # signed |theta|
    k = math.sqrt(1.0 + t * t)
    return axis_angle(n, math.atan(t)) @ Q, np.array([k, k, 1.0])


def _rest_rotation(rod_frame) -> np.ndarray:
    """Rotation of an undeformed segment: y along the rod (x of the rod frame), right-handed."""
    x, y, z = rod_frame[:, 0], rod_frame[:, 1], rod_frame[:, 2]
    return np.column_stack([z, x, y])


# --------------------------------------------------------------------------------------------
# modes -> motions


def check_mode_numbers(modes, n_dof: int) -> list:
    """Validated 1-based mode numbers (a list of distinct ints in 1..n_dof).

    Raises
    ------
    SrrrPinError
        Empty list, a number out of range, not an integer or listed twice.
    """
    modes = list(modes)
    if not modes:
        raise SrrrPinError("no mode to animate: give at least one mode number")
    seen = set()
    for k in modes:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise SrrrPinError(f"mode number must be an integer, got {k!r}")
        if not 1 <= k <= n_dof:
            raise SrrrPinError(f"mode {k} does not exist: the model has {n_dof} modes (1..{n_dof})")
        if k in seen:
            raise SrrrPinError(f"mode {k} is listed twice")
        seen.add(int(k))
    return [int(k) for k in modes]


def check_scale(scale: float) -> float:
    """``scale`` as a positive finite float, else :class:`SrrrPinError`."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise SrrrPinError(f"scale must be a positive number, got {scale!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise SrrrPinError(f"scale must be a positive finite number, got {scale!r}")
    return value


def mode_motions(model, data, modes, scale: float = 1.0, fraction: float = DEFAULT_FRACTION,
                 segment_length: float = SEGMENT_LENGTH) -> list:
    """The drawn motions of ``modes`` at the pose set in ``data``.

    Parameters
    ----------
    model : Model
    data : Data
        With a pose set; its modes are computed (up to the highest requested) if
        it holds fewer.
    modes : sequence of int
        1-based mode numbers.
    scale : float
        Factor on the default amplitude.
    fraction : float
        Largest drawn displacement over the robot's size, before ``scale``.
    segment_length : float
        Target length (m) of the drawn tube segments.

    Returns
    -------
    list of ModeMotion
        In the order of ``modes``.
    """
    from .interpolation import platform_displacements, rod_displacements
    from .modal import compute_modes

    if data.geometry is None:
        raise SrrrPinError("set a pose first (set_pose) before animating modes")
    modes = check_mode_numbers(modes, model.n_dof)
    scale = check_scale(scale)
    if data.modes is None or data.modes.shape[1] < max(modes):
        compute_modes(model, data, max(modes))
    X = data.modes[:, [k - 1 for k in modes]]
    samples = rod_samples(model, segment_length)
    geometry = data.geometry
    points, disp = {}, {}
    for (limb, rod), s in samples.items():
        P = geometry.points[limb - 1]
        j = ROD_NAMES.index(rod)
        points[(limb, rod)] = P[j] + s[:, None] * (P[j + 1] - P[j])
        disp[(limb, rod)] = rod_displacements(model, data, X, limb, rod, s)[:, :3]  # (p, 3, k)
    corners = [model.parameters.corner(limb) for limb in LIMBS]
    corner_disp = platform_displacements(model, data, X, corners)
    peak = np.max([np.linalg.norm(u, axis=1).max(axis=0) for u in disp.values()]
                  + [np.linalg.norm(corner_disp, axis=1).max(axis=0)], axis=0)  # (k,)
    target = fraction * scale * robot_size(geometry)
    o = model.layout.o
    out = []
    for i, k in enumerate(modes):
        a = target / peak[i] if peak[i] > 0 else 0.0
        out.append(ModeMotion(
            number=k, freq_hz=float(data.freq_hz[k - 1]), amplitude=float(a),
            rod_points=points,
            rod_displacements={key: a * u[:, :, i] for key, u in disp.items()},
            platform_translation=a * X[o:o + 3, i], platform_rotation=a * X[o + 3:o + 6, i],
        ))
    return out


# --------------------------------------------------------------------------------------------
# the meshcat scene


class _Scene:
    """Thin wrapper of a ``meshcat.Visualizer`` that counts the meshes it adds."""

    def __init__(self, vis):
        self.vis = vis
        self.meshes = 0

    def put(self, path, geometry, material, transform=None, visible=None):
        node = self.vis[path]
        node.set_object(geometry, material)
        self.meshes += 1
        if transform is not None:
            node.set_transform(transform)
        if visible is not None:
            node.set_property("visible", visible)
        return node


def _material(color, opacity=1.0):
    import meshcat.geometry as mg

    return mg.MeshLambertMaterial(color=color, opacity=opacity)


def _draw_undeformed(vis, model, data) -> int:
    """The URDF robot at the pose through Pinocchio's MeshcatVisualizer; returns its number of meshes."""
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    from .urdf import urdf_string

    visual_model = pin.buildGeomFromUrdfString(model.pin_model, urdf_string(model.parameters), pin.GeometryType.VISUAL)
    viz = MeshcatVisualizer(model.pin_model, None, visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName="undeformed", visual_color=list(GHOST_RGBA))
    viz.display(data.q)
    return visual_model.ngeoms


def _set_camera(vis, geometry) -> None:
    radius = float(np.linalg.norm(np.asarray(geometry.points).reshape(-1, 3), axis=1).max())
    direction = np.asarray(CAMERA_DIRECTION, dtype=float)
    c = CAMERA_DISTANCE * radius * direction / np.linalg.norm(direction)
    vis["/Cameras/default"].set_transform(np.eye(4))
    # the default camera node is rotated by +90 deg about x (three.js is y-up): world (x, y, z) = local (x, -z, y)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(c[0]), float(c[2]), float(-c[1])])


def build_scene(vis, model, data, motions, undeformed: bool = True) -> int:
    """Draw the robot and animate ``motions`` on a ``meshcat.Visualizer``.

    Parameters
    ----------
    vis : meshcat.Visualizer
    model, data : Model, Data
        The pose set in ``data`` (the one ``motions`` were computed at).
    motions : list of ModeMotion
    undeformed : bool
        Also draw the undeformed URDF robot (Pinocchio's ``MeshcatVisualizer``).

    Returns
    -------
    int
        Number of meshes in the scene (the page's readiness check waits for them).
    """
    import meshcat.animation as ma
    import meshcat.geometry as mg

    geometry = data.geometry
    p = model.parameters
    radius = p.rod_outer_diameter / 2.0
    scene = _Scene(vis)
    vis["modes"].delete()
    _set_camera(vis, geometry)
    # the wall patch and the feet anchors
    feet = geometry.points[:, 3]
    span = np.ptp(feet[:, :2], axis=0) + 4 * radius
    wall = np.eye(4)
    wall[:2, 3] = feet[:, :2].mean(axis=0)
    wall[2, 3] = -0.006
    scene.put("robot/wall", mg.Box([float(span[0]), float(span[1]), 0.01]), _material(WALL_COLOR, 0.5), wall)
    for limb in LIMBS:
        T = np.eye(4)
        T[:3, 3] = feet[limb - 1] - [0.0, 0.0, 0.01]
        scene.put(f"robot/feet/limb{limb}", mg.Box([3 * radius, 3 * radius, 0.02]), _material(FOOT_COLOR), T)
    if undeformed:
        scene.meshes += _draw_undeformed(vis, model, data)

    fps = KEYFRAMES_PER_PERIOD / DISPLAY_PERIOD_S
    anim = ma.Animation(default_framerate=fps)
    phases = np.sin(2 * np.pi * np.arange(KEYFRAMES_PER_PERIOD + 1) / KEYFRAMES_PER_PERIOD)
    half = p.platform_half_width
    for i, m in enumerate(motions):
        root = f"modes/{m.label}"
        vis[root].set_property("visible", i == 0)
        # rods: unit cylinders between consecutive sampled points
        rod_geom = mg.Cylinder(1.0, radius)
        for (limb, rod), pts in m.rod_points.items():
            rest = _rest_rotation(geometry.rod_frames[limb - 1, ROD_NAMES.index(rod)])
            u = m.rod_displacements[(limb, rod)]
            for j in range(len(pts) - 1):
                path = f"{root}/rods/limb{limb}_{rod}/{j}"
                T, length = segment_transform(pts[j], pts[j + 1], rest)
                scene.put(path, rod_geom, _material(ROD_COLOR), T)
                vis[path].set_property("scale", [1.0, length, 1.0])
                for f, s in enumerate(phases):
                    T, length = segment_transform(pts[j] + s * u[j], pts[j + 1] + s * u[j + 1], rest)
                    frame = anim.at_frame(vis, f)[path]
                    frame.set_transform(T)
                    frame.set_property("scale", "vector3", [1.0, length, 1.0])
        # joints: spheres at the ends of the rods (A, B, C on their first rod, D at the end of CD)
        sphere = mg.Sphere(1.15 * radius)
        for limb in LIMBS:
            for j, joint in enumerate((*JOINT_NAMES, "D")):
                rod, end = (ROD_NAMES[j], 0) if j < 3 else ("CD", -1)
                x0, u = m.rod_points[(limb, rod)][end], m.rod_displacements[(limb, rod)][end]
                path = f"{root}/joints/limb{limb}_{joint}"
                scene.put(path, sphere, _material(JOINT_COLOR), _translation(x0))
                for f, s in enumerate(phases):
                    anim.at_frame(vis, f)[path].set_transform(_translation(x0 + s * u))
        # platform: outer node = rotation R Q and stretch (k, k, 1), inner node = Q^T R0 (static)
        Q = platform_frame(m.platform_rotation)
        inner = np.eye(4)
        inner[:3, :3] = Q.T @ geometry.rotation
        path = f"{root}/platform"
        scene.put(f"{path}/plate", mg.Box([2 * half, 2 * half, 1.3 * p.platform_thickness]), _material(PLATFORM_COLOR),
                  inner)
        for f, s in enumerate(phases):
            R, k = platform_motion(s * m.platform_rotation, Q)
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = geometry.origin + s * m.platform_translation
            frame = anim.at_frame(vis, f)[path]
            frame.set_transform(T)
            frame.set_property("scale", "vector3", [float(v) for v in k])
        vis[path].set_transform(_translation(geometry.origin))
    if motions:
        vis.set_animation(anim, play=True, repetitions=math.inf)
    return scene.meshes


def _translation(x) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = x
    return T


# --------------------------------------------------------------------------------------------
# pages, server, screenshots

_CONTROLS_JS = """
<script>
// srrr-pin: '#mode=K' shows mode K only; '#t=SECONDS' stops the animation at that time.
(function () {
  var query = new URLSearchParams(window.location.hash.slice(1));
  var expected = __MESHES__;
  function meshes() {
    var n = 0;
    viewer.scene_tree.find(["meshcat"]).object.traverse(function (o) { if (o.isMesh) { n++; } });
    return n;
  }
  function apply() {
    var anim = viewer.animator;
    if (meshes() < expected || (__ANIMATED__ && anim.actions.length === 0)) {
      setTimeout(apply, 20);
      return;
    }
    if (query.has("mode")) {
      var modes = viewer.scene_tree.find(["meshcat", "modes"]);
      var wanted = "mode " + query.get("mode") + " (";
      Object.keys(modes.children).forEach(function (name) {
        modes.children[name].set_property("visible", name.indexOf(wanted) === 0);
      });
    }
    if (query.has("t")) {
      anim.pause();
      anim.seek(parseFloat(query.get("t")));
    }
    viewer.set_dirty();
    document.body.setAttribute("data-srrr-ready", "1");
  }
  if (query.has("mode") || query.has("t")) { apply(); }
})();
</script>
"""


def page_from_scene(vis, meshes: int, title: str = "MeshCat", animated: bool = True, caption: str = "") -> str:
    """meshcat's static export of ``vis`` (``static_html()``) with srrr-pin's fragment controls and title."""
    html = vis.static_html()
    controls = _CONTROLS_JS.replace("__MESHES__", str(int(meshes)))
    controls = controls.replace("__ANIMATED__", "true" if animated else "false")
    if caption:
        controls += ('<div style="position:absolute;left:8px;bottom:6px;font:13px sans-serif;color:#fff;'
                     f'text-shadow:0 0 3px #000;pointer-events:none">{escape(caption)}</div>\n')
    at = html.rfind("</body>")
    html = html[:at] + controls + html[at:]
    return html.replace("<title>MeshCat</title>", f"<title>{escape(title)}</title>", 1)


def _caption(data, motions) -> str:
    freqs = ", ".join(f"{m.number}: {m.freq_hz:.2f} Hz" for m in motions)
    switch = "; switch: Open Controls > Scene > meshcat > modes" if len(motions) > 1 else ""
    return f"srrr-pin {data.pose.name}, mode {freqs} (drawn period {DISPLAY_PERIOD_S:g} s{switch})"


def _visualizer(zmq_url=None):
    """``meshcat.Visualizer(zmq_url)`` without meshcat's banner on stdout."""
    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer(zmq_url=zmq_url)


class _LocalServer:
    """A meshcat ``Visualizer`` on its own zmq server subprocess, closed on exit."""

    def __init__(self, zmq_url=None):
        self.vis = _visualizer(zmq_url)

    def __enter__(self):
        return self.vis

    def __exit__(self, *exc):
        close_visualizer(self.vis)


def close_visualizer(vis) -> None:
    """Close the zmq socket of ``vis`` and stop the server subprocess it started, if any."""
    window = vis.window
    window.zmq_socket.close(linger=0)
    proc = getattr(window, "server_proc", None)
    if proc is not None:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()


def animation_html(model, data, modes, scale: float = 1.0, undeformed: bool = True) -> str:
    """The self-contained HTML page animating ``modes`` at the pose set in ``data``.

    Starts a meshcat server subprocess for the export (meshcat keeps the scene
    there) and stops it.  No network is used, and the page needs none.
    """
    motions = mode_motions(model, data, modes, scale)
    with _LocalServer() as vis:
        meshes = build_scene(vis, model, data, motions, undeformed)
        title = f"srrr-pin: {data.pose.name}, mode{'s' if len(motions) > 1 else ''} " + \
            ", ".join(str(m.number) for m in motions)
        return page_from_scene(vis, meshes, title, caption=_caption(data, motions))


def write_animation(path, model, data, modes, scale: float = 1.0, undeformed: bool = True) -> Path:
    """Write :func:`animation_html` to ``path``; returns the path."""
    path = Path(path)
    if not path.parent.is_dir():
        raise SrrrPinError(f"{path}: directory {path.parent} does not exist")
    path.write_text(animation_html(model, data, modes, scale, undeformed), encoding="utf-8")
    return path


def inline_html(html: str, height: int = 480) -> str:
    """An ``<iframe srcdoc=...>`` showing a page inline (a notebook cell: ``IPython.display.HTML``)."""
    quoted = html.replace("&", "&amp;").replace('"', "&quot;")
    return f'<iframe srcdoc="{quoted}" style="width: 100%; height: {int(height)}px; border: none"></iframe>'


def empty_scene_html() -> str:
    """An empty meshcat scene exported the same way as :func:`animation_html` (a reference for tests)."""
    with _LocalServer() as vis:
        return page_from_scene(vis, 0, animated=False)


def serve(model, data, modes, scale: float = 1.0, zmq_url=None, block: bool = True, out=None):
    """Show the animation live in a meshcat server.

    Parameters
    ----------
    zmq_url : str, optional
        An already running ``meshcat-server``; by default one is started (and
        stopped when this returns).
    block : bool
        Keep serving until interrupted (Ctrl-C).  With ``block=False`` the
        visualizer is returned and the caller closes it (:func:`close_visualizer`).
    out : path, optional
        Also write the static page there.

    Returns
    -------
    meshcat.Visualizer or None
        The visualizer when ``block`` is false.
    """
    motions = mode_motions(model, data, modes, scale)
    vis = _visualizer(zmq_url)
    try:
        meshes = build_scene(vis, model, data, motions)
        if out is not None:
            Path(out).write_text(page_from_scene(vis, meshes, caption=_caption(data, motions)), encoding="utf-8")
        print(f"meshcat: {vis.url()}  ({_caption(data, motions)})", flush=True)
        if not block:
            return vis
        try:
            _wait_until_interrupted()
        except KeyboardInterrupt:
            pass
    except BaseException:
        close_visualizer(vis)
        raise
    close_visualizer(vis)
    return None


def _wait_until_interrupted() -> None:
    """Sleep until Ctrl-C (KeyboardInterrupt)."""
    while True:
        time.sleep(3600)


def page_commands(html: str) -> list:
    """The meshcat commands embedded in a static page (decoded msgpack dicts), in page order.

    Each has ``type`` (``set_object``, ``set_transform``, ``set_property``,
    ``set_animation``) and ``path`` (e.g. ``/meshcat/modes/...``).
    """
    import umsgpack

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def find_chromium() -> str:
    """Path of a chromium executable: ``$SRRR_PIN_CHROMIUM``, ``chromium`` or ``chromium-browser`` on PATH."""
    for candidate in (os.environ.get("SRRR_PIN_CHROMIUM"), shutil.which("chromium"),
                      shutil.which("chromium-browser"), "/usr/bin/chromium"):
        if candidate and os.path.exists(candidate):
            return candidate
    raise SrrrPinError("chromium not found: install Debian's chromium (apt-get install chromium) "
                       "or set SRRR_PIN_CHROMIUM")


def render_png(url: str, png, width: int = 800, height: int = 600, budget_ms: int = 1000,
               timeout_s: float = 60.0, attempts: int = 3) -> Path:
    """Screenshot of a page in headless chromium (no network but 127.0.0.1; software WebGL).

    Parameters
    ----------
    url : str
        ``file://`` or ``http://127.0.0.1`` URL, or a local path, of the page, with
        its fragment (``#t=0.5``, ``#mode=2``).
    png : path
        Output image.
    width, height : int
        Window size (pixels).
    budget_ms : int
        Virtual time the page runs before the screenshot (ms).
    timeout_s : float
        Wall time one chromium run may take (s); a run takes a few seconds.
    attempts : int
        chromium runs tried, each with a fresh profile, before giving up.

    Raises
    ------
    RuntimeError
        chromium failed, or hung in every attempt.

    Notes
    -----
    A page applies its fragment once all its meshes are loaded (its body then
    carries ``data-srrr-ready="1"``); a budget of 1000 ms is plenty for the
    pages written here.  (chromium's ``--dump-dom`` would show that attribute,
    but together with ``--screenshot`` it can hang when the budget is short.)
    Headless chromium also hangs now and then on a loaded machine (seen once in
    CI: a run that normally takes seconds did not end in 90 s); such a run is
    killed and retried.
    """
    png = Path(png)
    if "://" not in url:
        path, _, fragment = str(url).partition("#")
        url = Path(path).resolve().as_uri() + (f"#{fragment}" if fragment else "")
    chromium = find_chromium()
    for attempt in range(1, max(1, attempts) + 1):
        png.unlink(missing_ok=True)
        with tempfile.TemporaryDirectory(prefix="srrr-chromium-") as profile:
            cmd = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}",
                   f"--virtual-time-budget={int(budget_ms)}", f"--screenshot={png.resolve()}", url]
            # a session of its own, so that a hung run is killed with its renderer and GPU processes
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
            try:
                _, stderr = proc.communicate(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                if attempt < attempts:
                    continue
                raise RuntimeError(f"chromium hung: no screenshot of {url} within {timeout_s} s, "
                                   f"{attempts} attempts") from None
        if proc.returncode != 0 or not png.exists():
            raise RuntimeError(f"chromium failed ({proc.returncode}): {stderr[-2000:]}")
        return png
