"""Mode shapes at any point: along the rods through the beam shape functions, on the rigid platform.

These are what a sensor sees (calibration), what the animation draws, and what
is compared with another FE code's nodal shapes.
"""

from __future__ import annotations

import numpy as np

from .assembly import rod_row_offsets
from .beam import shape_matrix
from .coordinates import platform_point_map, rod_node_positions
from .parameters import ROD_NAMES


def rod_displacements(model, data, vectors, limb: int, rod: str, s) -> np.ndarray:
    """Displacements and rotations along a rod for coordinate vectors.

    Parameters
    ----------
    model : Model
    data : Data
        With a pose set and ``data.rod_gamma`` assembled.
    vectors : ndarray, shape (n,) or (n, k)
        Coordinate vectors (e.g. ``data.modes``).
    limb : int
    rod : {'AB', 'BC', 'CD'}
    s : array_like, shape (p,)
        Positions along the rod in [0, 1] from its first-named joint.

    Returns
    -------
    ndarray, shape (p, 6, k)
        ``(d_x, d_y, d_z, r_x, r_y, r_z)`` in world axes (m, rad per unit coordinate).
    """
    X = np.asarray(vectors, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    s = np.atleast_1d(np.asarray(s, dtype=float))
    if np.any((s < 0) | (s > 1)) or not np.all(np.isfinite(s)):
        raise ValueError(f"positions along the rod must lie in [0, 1], got {s}")
    if data.rod_gamma is None:
        from .assembly import assemble

        assemble(model, data)
    r = model.rods[(limb, rod)]
    base = rod_row_offsets(model)[(limb, rod)]
    nn = len(r.dof_nodes_s)
    nodal = data.rod_gamma[base:base + 6 * nn] @ X  # (6 nodes, k), world axes
    frame = data.geometry.rod_frames[limb - 1, ROD_NAMES.index(rod)]
    local = np.einsum("ji,njk->nik", frame, nodal.reshape(nn, 2, 3, -1).reshape(nn * 2, 3, -1))
    local = local.reshape(nn * 6, -1)
    if r.recovery is not None:  # condensed rod: all nodes from the end nodes and the modal coordinates
        first, count = model.layout.rod_modes.get((limb, rod), (0, 0))
        local = r.recovery @ np.vstack([local, X[first:first + count]])
    element = np.clip(np.searchsorted(r.nodes_s, s, side="right") - 1, 0, len(r.sections) - 1)
    out = np.zeros((s.size, 6, X.shape[1]))
    for e in np.unique(element):
        pick = element == e
        s0, s1 = r.nodes_s[e], r.nodes_s[e + 1]
        xi = (s[pick] - s0) / (s1 - s0)
        N = shape_matrix(xi, (s1 - s0) * r.length, r.sections[e])  # (q, 6, 12)
        u_local = np.einsum("qij,jk->qik", N, local[6 * e:6 * e + 12])
        out[pick, :3] = np.einsum("ab,qbk->qak", frame, u_local[:, :3])
        out[pick, 3:] = np.einsum("ab,qbk->qak", frame, u_local[:, 3:])
    return out


def platform_displacements(model, data, vectors, points_uvw) -> np.ndarray:
    """Displacements of points fixed to the rigid platform.

    Parameters
    ----------
    vectors : ndarray, shape (n,) or (n, k)
    points_uvw : array_like, shape (p, 3)
        Positions in the platform frame (m).

    Returns
    -------
    ndarray, shape (p, 3, k)
        World-axis displacements (m per unit coordinate).
    """
    X = np.asarray(vectors, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    points = np.atleast_2d(np.asarray(points_uvw, dtype=float))
    if model.layout.plate is not None:  # the elastic plate: through its nodes (platform_point_map)
        R = data.geometry.rotation
        return np.stack([platform_point_map(model.layout, R, p, 3) @ X for p in points])
    o = model.layout.o
    d, rot = X[o:o + 3], X[o + 3:o + 6]  # (3, k)
    arms = points @ data.geometry.rotation.T  # world p - o
    return d[None] + np.cross(rot.T[None, :, :], arms[:, None, :]).transpose(0, 2, 1)


def sensor_matrix(model, data, sensors) -> np.ndarray:
    """Linear map from coordinates to sensor displacements.

    Rod sensors go through the beam shape functions at their s, platform sensors
    through the rigid platform motion (and the elastic plate's, with ``platform_compliance``),
    sensors on the hybrid robot's arm (``arm.<link>``, u, v, w in that link's frame) through
    the arm's kinematics (its ``point_map``, :class:`~srrr_pin.core.model.ArmLike`).

    Raises
    ------
    DataFormatError
        A sensor on the arm of a model without one, or on an unknown link.

    Parameters
    ----------
    sensors : sequence of Sensor
        (:class:`srrr_pin.io.measured.Sensor`).

    Returns
    -------
    ndarray, shape (3 * n_sensors, n)
        Rows: sensor 1 (dx, dy, dz), sensor 2, ... in world axes.
    """
    n = model.layout.n
    out = np.zeros((3 * len(sensors), n))
    eye = None
    for k, s in enumerate(sensors):
        if s.body.startswith("arm."):
            gamma = _arm_sensor_map(model, data, s)
            out[3 * k:3 * k + 3, gamma.cols] = gamma.values
        elif s.body == "platform" and model.layout.plate is not None:
            gamma = platform_point_map(model.layout, data.geometry.rotation, s.uvw, 3)
            out[3 * k:3 * k + 3, gamma.cols] = gamma.values
        elif s.body == "platform":
            o = model.layout.o
            arm = data.geometry.rotation @ np.asarray(s.uvw, dtype=float)
            out[3 * k:3 * k + 3, o:o + 3] = np.eye(3)
            # d = d_o + r_o x arm = d_o - [arm x] r_o
            x, y, z = arm
            out[3 * k:3 * k + 3, o + 3:o + 6] = -np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        else:
            if eye is None:
                eye = np.eye(n)
            out[3 * k:3 * k + 3] = rod_displacements(model, data, eye, s.limb, s.rod, [s.s])[0, :3]
    return out


def _no_arm(model, s):
    if getattr(model, "arm", None) is None:
        from ..errors import DataFormatError

        raise DataFormatError(f"sensor {s.name} is on the arm ({s.body}) but the model has no arm "
                              "(give a model file with an 'arm' object)")


def _arm_sensor_map(model, data, s):
    _no_arm(model, s)  # the arm is duck-typed (core.model.ArmLike): the core does not import srrr_pin.arm
    return model.arm.point_map(model.layout, data.geometry, s.body[4:], s.uvw, getattr(data, "pose", None))


def sensor_positions(geometry, sensors, model=None, pose=None) -> np.ndarray:
    """World positions of sensors at a pose.

    Parameters
    ----------
    geometry : LimbGeometry
        The pose's geometry (``data.geometry`` once a pose is set).
    sensors : sequence of Sensor
        (:class:`srrr_pin.io.measured.Sensor`): on the platform at ``uvw`` (platform frame), on a rod
        at ``s`` along it from its first-named joint, on the arm (``arm.<link>``) at ``uvw`` in the link's frame.
    model : Model, optional
        Needed for sensors on the arm.
    pose : Pose, optional
        For sensors on the arm: the pose's own arm configuration (``Pose.arm_q_deg``), if it gives one.

    Returns
    -------
    ndarray, shape (n_sensors, 3)
        Positions in world axes (m).
    """
    out = np.zeros((len(sensors), 3))
    for k, s in enumerate(sensors):
        if s.body == "platform":
            out[k] = geometry.origin + geometry.rotation @ np.asarray(s.uvw, dtype=float)
        elif s.body.startswith("arm."):
            _no_arm(model, s)
            out[k] = model.arm.point_position(geometry, s.body[4:], s.uvw, pose)
        else:
            out[k] = rod_node_positions(geometry, s.limb, s.rod, [s.s])[0]
    return out
