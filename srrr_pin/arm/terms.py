"""The arm's terms in the generic assembler (:mod:`srrr_pin.arm`; no import of the assembler, no circle).

Coordinates.  The arm adds six independent coordinates after all others
(``arm.q1`` .. ``arm.q6``, :attr:`CoordinateLayout.arm
<srrr_pin.core.coordinates.CoordinateLayout>`): the deflection of each joint, the
relative rotation (rad) of its child body about its axis.  The structure stays
72 t - 6 + 6 coordinates, no constraint equation.

Mass.  The arm's root frame moves rigidly with the platform at ``mount``: its small
displacement is that of the platform point ``mount`` (world axes,
:func:`~srrr_pin.core.coordinates.platform_point_map`; on an elastic platform the base
is bolted over a square of the plate, whose nodes move rigidly with one master node, and
the mount point with them: :data:`srrr_pin.core.plate.MOUNT_PATCH`) turned into root
axes, ``blockdiag(R^T, R^T)`` with R the platform's orientation (root axes = platform
axes).  That is the free flyer's velocity convention of Pinocchio, (v, omega) in the root
frame, so the term is
``("M", pin.crba(q), Gamma)`` with Gamma (12, n) = [root map; the six arm coordinates].

Stiffness.  ``("K", diag(k), the six arm coordinates)``: a torsional spring per joint,
rigid in the other five directions (they carry no coordinate).
"""

from __future__ import annotations

import numpy as np

from ..core.coordinates import LocalMap, platform_point_map, selection

#: Number of revolute joints of the arm (its joint-deflection coordinates).
ARM_JOINTS = 6


def _turn(rotation) -> np.ndarray:
    """blockdiag(R^T, R^T), shape (..., 6, 6)."""
    rotation = np.asarray(rotation, dtype=float)
    Rt = np.swapaxes(rotation, -1, -2)
    T = np.zeros(rotation.shape[:-2] + (6, 6))
    T[..., :3, :3] = T[..., 3:, 3:] = Rt
    return T


def arm_map(arm, layout, geometry) -> LocalMap:
    """Gamma from the coordinates to the arm's 12 velocities of Pinocchio's free flyer: shape (12, n).

    Rows 0-5: the root frame's small displacement (translation of its origin, rotation)
    in root axes; rows 6-11: the joint deflections.  A batch of P poses in ``geometry``
    gives values of shape (P, 12, c).
    """
    if layout.arm is None:
        raise ValueError("the coordinate layout has no arm coordinates")
    base = platform_point_map(layout, geometry.rotation, arm.spec.mount)  # world axes
    local = _turn(geometry.rotation) @ base.values  # root (= platform) axes
    c = base.cols.size
    values = np.zeros(local.shape[:-2] + (6 + ARM_JOINTS, c + ARM_JOINTS))
    values[..., :6, :c] = local
    values[..., 6:, c:] = np.eye(ARM_JOINTS)
    cols = np.concatenate([base.cols, np.arange(layout.arm, layout.arm + ARM_JOINTS)])
    order = np.argsort(cols)
    return LocalMap(cols[order], values[..., order], layout.n)


def arm_terms(arm, layout, geometry) -> list:
    """The arm's terms ``(matrix, C, Gamma)``: its rigid mass (Pinocchio's crba at q) and its six joint springs."""
    return [("M", arm.M, arm_map(arm, layout, geometry)),
            ("K", np.diag(arm.stiffness), selection(layout, layout.arm, ARM_JOINTS))]
