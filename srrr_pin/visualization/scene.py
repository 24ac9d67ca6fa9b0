"""Mode shapes made visible: meshcat animations, as a self-contained HTML page or live in a server.

Every drawn point moves by ``A sin(2 pi t / T) u`` where ``u`` is its modal
displacement, as FE post-processors animate modes:

* each rod is a chain of short tube segments between points along the rod,
  displaced through the beam shape functions
  (:func:`srrr_pin.core.interpolation.rod_displacements`), not straight lines between nodes;
* the platform moves with its rigid-body field ``d + theta x r`` (the ``X_o`` block,
  :func:`srrr_pin.core.interpolation.platform_displacements`), drawn exactly: a rotation by
  ``atan|theta|`` about ``theta`` with a stretch of ``sqrt(1 + |theta|^2)`` normal to it,
  so that the rods stay attached to its corners at any amplitude;
* the hybrid robot's arm links (a model with an ``arm``) move rigidly, each with its
  small rigid motion from the mode through the Gamma the model assembles the arm with
  (:func:`srrr_pin.arm.hybrid.link_motion_map`), drawn exactly as the platform is: a
  point x of a link is drawn at ``x + A sin(2 pi t / T) (v + omega x (x - o))``; each
  link is a sphere at its frame's origin and cylinders to the origins of the links it carries;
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
import re
import time
from html import escape
from pathlib import Path

import numpy as np

from ..core.parameters import JOINT_NAMES, LIMBS, ROD_NAMES
from ..errors import SrrrPinError
from ..io.outputs import atomic_file, check_output_file
from .motion import (
    ARM_COLOR,
    ARM_RADIUS,
    CAMERA_DIRECTION,
    CAMERA_DISTANCE,
    DISPLAY_PERIOD_S,
    FOOT_COLOR,
    GHOST_RGBA,
    JOINT_COLOR,
    KEYFRAMES_PER_PERIOD,
    PLATFORM_COLOR,
    ROD_COLOR,
    WALL_COLOR,
    _rest_rotation,
    check_mode_numbers,
    check_scale,
    mode_motions,
    platform_frame,
    platform_motion,
    segment_transform,
)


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

    from ..core.urdf import urdf_string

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
        for link in m.arm:
            _draw_arm_link(scene, anim, phases, f"{root}/arm/{link.name}", link)
    if motions:
        vis.set_animation(anim, play=True, repetitions=math.inf)
    return scene.meshes


def _draw_arm_link(scene, anim, phases, path, link) -> None:
    """One arm link, moving rigidly: its exact linear field as the platform's (rotation and stretch, see above).

    Node ``path``: rotation ``R Q`` and stretch ``(k, k, 1)`` at ``o + s A v``; its child
    ``frame``: ``Q^T R_link`` (static); under it, the link's cylinders and a sphere at its origin.
    """
    import meshcat.geometry as mg

    vis = scene.vis
    Q = platform_frame(link.rotation)
    inner = np.eye(4)
    inner[:3, :3] = Q.T @ link.placement[:3, :3]
    vis[f"{path}/frame"].set_transform(inner)
    scene.put(f"{path}/frame/origin", mg.Sphere(1.1 * ARM_RADIUS), _material(ARM_COLOR), np.eye(4))
    for j, end in enumerate(link.segments):
        # a cylinder's axis is y: start from -y where the segment points that way (rotation_between's one gap)
        rest = np.eye(3) if end[1] > -0.5 * np.linalg.norm(end) else np.diag([-1.0, -1.0, 1.0])
        T, length = segment_transform(np.zeros(3), end, rest)
        T[:3, 1] *= length  # the length in the matrix: a page's set_property may land before its set_transform
        scene.put(f"{path}/frame/{j}", mg.Cylinder(1.0, ARM_RADIUS), _material(ARM_COLOR), T)
    for f, s in enumerate(phases):
        R, k = platform_motion(s * link.rotation, Q)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = link.placement[:3, 3] + s * link.translation
        frame = anim.at_frame(vis, f)[path]
        frame.set_transform(T)
        frame.set_property("scale", "vector3", [float(v) for v in k])
    rest = np.eye(4)
    rest[:3, :3] = Q
    rest[:3, 3] = link.placement[:3, 3]
    vis[path].set_transform(rest)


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
        raise SrrrPinError(f"{path}: folder {path.parent} does not exist")
    page = animation_html(model, data, modes, scale, undeformed)
    with atomic_file(path) as tmp:
        tmp.write_text(page, encoding="utf-8")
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
            with atomic_file(out) as tmp:
                tmp.write_text(page_from_scene(vis, meshes, caption=_caption(data, motions)), encoding="utf-8")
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


def animate(model, pose="paper1", modes=(1,), scale: float = 1.0, out=None, live: bool = False, zmq_url=None):
    """What ``srrr-pin animate`` does: ``modes`` of ``model`` at ``pose`` (a named pose or a Pose) as the static
    page ``out`` (:func:`write_animation`), or live in a meshcat server until Ctrl-C (``live``, :func:`serve`;
    with ``out`` the page is written too).

    Returns
    -------
    data : Data
        At the pose, with the modes solved (``data.freq_hz``).
    modes : list of int
        The mode numbers, checked.

    Raises
    ------
    SrrrPinError
        Neither ``out`` nor ``live``; ``out`` in a folder that does not exist; a bad ``scale`` or mode number.
    """
    from ..core.kinematics import named_pose
    from ..core.model import set_pose

    if out is None and not live:
        raise SrrrPinError("animate: give --out FILE.html (a static page) or --serve (a live meshcat server)")
    if out is not None:
        check_output_file(out)  # the command line's check: a missing, unwritable or pseudo folder
    try:
        scale = check_scale(scale)
    except SrrrPinError as exc:
        raise SrrrPinError(f"--scale: {exc}") from None
    try:
        modes = check_mode_numbers(modes, model.n_dof)
    except SrrrPinError as exc:
        raise SrrrPinError(f"--mode: {exc}") from None
    data = model.createData()
    set_pose(model, data, named_pose(pose, model.parameters) if isinstance(pose, str) else pose)
    if live:
        serve(model, data, modes, scale, zmq_url=zmq_url, out=out)
    else:
        write_animation(out, model, data, modes, scale)
    return data, modes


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
