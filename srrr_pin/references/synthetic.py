"""Synthetic measured data from a truth model the calibration is not told about.

Used by the tests and the demo: frequencies with multiplicative noise, shapes at
the sensors with noise, an arbitrary scale and sign per mode, an arbitrary basis
inside repeated pairs, and missing modes.  The truth can be srrr-pin's own model
or the independent OpenSeesPy model (:mod:`srrr_pin.references.opensees`), so that the
calibration is also tested on data its own model did not produce.
"""

from __future__ import annotations

import numpy as np

from ..core.interpolation import sensor_matrix
from ..core.modal import compute_modes
from ..core.model import set_pose
from ..core.parameters import LIMBS
from ..correlation.pairing import canonical_basis, model_groups, sign_of
from ..io.measured import MeasuredData, PoseModes, Sensor

#: A sensor layout like a lab's: three platform points and the middle of every BC and CD rod.
DEFAULT_SENSORS = (
    Sensor("p1", "platform", None, (0.25, 0.25, 0.0)),
    Sensor("p2", "platform", None, (-0.25, 0.25, 0.0)),
    Sensor("p3", "platform", None, (0.0, -0.25, 0.0)),
    *(Sensor(f"l{i}{rod.lower()}", f"limb{i}.{rod}", 0.5) for rod in ("BC", "CD") for i in LIMBS),
)


def workspace_poses(base, n: int, seed: int = 0, radius: float = 0.07, z_range=(0.35, 0.40), yaw_deg: float = 3.0,
                    prefix: str = "S") -> list:
    """``n`` random reachable poses around ``base``'s feet: o within ``radius`` in x, y, z in ``z_range``."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        x, y = rng.uniform(-radius, radius, 2)
        z = rng.uniform(*z_range)
        yaw = rng.uniform(-yaw_deg, yaw_deg) if k % 3 == 0 else 0.0
        pose = type(base)(f"{prefix}{k + 1:02d}", (float(x), float(y), float(z)), (0.0, 0.0, float(yaw)), base.feet)
        out.append(pose)
    return out


def _truth_modes(model, pose, sensors, n_modes, source, truth_options=None):
    data = model.createData()
    set_pose(model, data, pose)
    f, phi = compute_modes(model, data, n_modes + 2)
    if source == "srrr":
        S = sensor_matrix(model, data, sensors)
        return f[:n_modes], (S @ phi[:, :n_modes]).T.reshape(n_modes, len(sensors), 3)
    if source != "opensees":
        raise ValueError(f"unknown truth source {source!r}")
    from .opensees import reference_modes

    options = dict(truth_options or {})
    if getattr(model, "arm", None) is not None and "arm" not in options:  # the hybrid robot: its own OpenSees arm
        from .opensees_hybrid import hybrid_arm_of

        options["arm"] = hybrid_arm_of(model, [(s.name, s.body[4:], s.uvw) for s in sensors
                                               if s.body.startswith("arm.")], pose)
    ref = reference_modes(model, data, n_modes, shapes=True, **options)
    shapes = np.zeros((n_modes, len(sensors), 3))
    R = data.geometry.rotation
    plate = sorted(k[1:] for k in ref.node_tags if k[0] == "plate")
    for j, s in enumerate(sensors):
        if s.body.startswith("arm."):
            shapes[:, j] = ref.shapes[ref.node_tags[("arm", "point", s.name)]][:, :3]
        elif s.body == "platform" and plate:
            shapes[:, j] = _on_plate(ref, plate, model.parameters.platform_half_width, R, s.uvw)
        elif s.body == "platform":
            nodal = ref.shapes[ref.node_tags[("o",)]]  # (modes, 6)
            arm = R @ np.asarray(s.uvw)
            shapes[:, j] = nodal[:, :3] + np.cross(nodal[:, 3:], arm)
        else:
            nodes = model.rods[(s.limb, s.rod)].nodes_s
            k = int(np.argmin(np.abs(nodes - s.s)))
            if abs(nodes[k] - s.s) > 1e-9:
                raise ValueError(f"OpenSees truth needs sensor {s.name} on a node (s = {s.s})")
            shapes[:, j] = ref.shapes[ref.node_tags[(s.limb, s.rod, k)]][:, :3]
    return ref.freq_hz, shapes


def _on_plate(ref, plate, half_width, R, uvw) -> np.ndarray:
    """Displacement (modes, 3) of a point on OpenSees' elastic platform: bilinear in its shell element.

    ``plate`` are the (i, j) indices of the reference's regular plate mesh over
    [-a, a]^2 (a = ``half_width``, platform axes); the point's height w above the plate
    adds the nodes' rotation about it.
    """
    n = max(i for i, _ in plate)
    x = np.clip((np.asarray(uvw[:2], dtype=float) + half_width) / (2.0 * half_width / n), 0.0, n)
    i, j = (min(int(c), n - 1) for c in x)
    xi, eta = x[0] - i, x[1] - j
    arm = R @ np.array([0.0, 0.0, uvw[2]])
    out = 0.0
    for di, dj, w in ((0, 0, (1 - xi) * (1 - eta)), (1, 0, xi * (1 - eta)), (1, 1, xi * eta), (0, 1, (1 - xi) * eta)):
        nodal = ref.shapes[ref.node_tags[("plate", i + di, j + dj)]]
        out = out + w * (nodal[:, :3] + np.cross(nodal[:, 3:], arm))
    return out


def solver_independent(freq_hz, shapes):
    """The truth's modes at the sensors as no eigen solver's choice of sign or basis shapes them.

    An eigen solver returns each mode with an arbitrary sign, and a repeated group in an arbitrary basis
    (OpenSees' ARPACK returned another one after other models had been solved in the same process):
    noise added to those would make other data from the same seed.  So each mode takes the sign of
    :func:`~srrr_pin.correlation.pairing.sign_of`, and each repeated group (within 1e-6) becomes the
    canonical orthonormal basis of
    its span (:func:`~srrr_pin.correlation.pairing.canonical_basis`), before the seed's basis and noise.

    Parameters
    ----------
    freq_hz : ndarray, shape (n,)
    shapes : ndarray, shape (n, sensors, 3)

    Returns
    -------
    (ndarray, ndarray)
        ``freq_hz`` and the shapes.
    """
    out = np.array(shapes, dtype=float, copy=True)
    for g in model_groups(freq_hz, 1e-6):
        rows = list(g)
        flat = out[rows].reshape(len(g), -1)
        if len(g) > 1:
            out[rows] = canonical_basis(flat.T).T.reshape(out[rows].shape)
        else:
            out[rows] = out[rows] * sign_of(flat.T)[0]
    return freq_hz, out


def synthesize(model, poses, sensors=DEFAULT_SENSORS, n_modes: int = 6, freq_noise: float = 0.003,
               shape_noise: float = 0.03, missing: float = 0.1, with_shapes: bool = True, seed: int = 0,
               source: str = "srrr", spurious: int = 0, n_missing: int | None = None,
               truth_options: dict | None = None) -> MeasuredData:
    """Measured data of ``model`` (the truth) at ``poses``.

    Parameters
    ----------
    model : Model
        Truth model (its effects are what calibration should find).
    poses : list of Pose
    sensors : sequence of Sensor
    n_modes : int
        Modes per pose before dropping missing ones.
    freq_noise : float
        Relative standard deviation of the frequencies.
    shape_noise : float
        Standard deviation of each shape component relative to the shape's RMS.
    missing : float
        Probability that a mode is missing (never the whole pose).
    with_shapes : bool
    seed : int
    source : {'srrr', 'opensees'}
        The truth's solver.  A truth with an arm (the hybrid robot) gets the independent
        OpenSees arm (:mod:`~srrr_pin.references.opensees_hybrid`, with the joint springs the
        truth uses); sensors on the arm (``arm.<link>``) are massless nodes rigidly linked
        to their link there.
    spurious : int
        Measured modes that are no mode of the robot (a cable's or a bracket's local resonance): a
        random shape at a random frequency between the pose's first and last, in as many random poses.
    n_missing : int, optional
        Exactly this many modes missing (at random, never a whole pose) instead of ``missing``.
    truth_options : dict, optional
        Options of the OpenSees truth (:func:`~srrr_pin.references.opensees.opensees_modes`), e.g.
        ``links``: springs that no effect family describes.
    """
    rng = np.random.default_rng(seed)
    sensors = list(sensors)
    modes = {}
    gone = set()
    if n_missing is not None:
        slots = [(p.name, k) for p in poses for k in range(n_modes)]
        gone = {slots[i] for i in rng.choice(len(slots), size=n_missing, replace=False)}
    extra = {}
    if spurious:
        for i in rng.choice(len(poses), size=spurious, replace=spurious > len(poses)):
            extra[poses[int(i)].name] = extra.get(poses[int(i)].name, 0) + 1
    for pose in poses:
        # two modes beyond the last: a repeated pair that the last mode is one of is then seen whole
        f, shapes = solver_independent(*_truth_modes(model, pose, sensors, n_modes + 2, source, truth_options))
        f, shapes = f[:n_modes], shapes[:n_modes]
        # an arbitrary basis inside repeated groups
        for g in model_groups(f, 1e-6):
            if len(g) > 1:
                q, _ = np.linalg.qr(rng.normal(size=(len(g), len(g))))
                shapes[list(g)] = np.einsum("ab,bsc->asc", q, shapes[list(g)])
        f_meas = f * (1.0 + freq_noise * rng.normal(size=f.size))
        noisy = []
        for k in range(n_modes):
            sh = shapes[k] / np.sqrt(np.mean(shapes[k] ** 2))
            sh = sh + shape_noise * rng.normal(size=sh.shape)
            noisy.append(sh * rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0))
        if n_missing is None:
            keep = [k for k in range(n_modes) if rng.uniform() >= missing]
        else:
            keep = [k for k in range(n_modes) if (pose.name, k) not in gone]
        if not keep:
            keep = [0]
        for _ in range(extra.get(pose.name, 0)):  # a local resonance: a shape of its own
            f_meas = np.append(f_meas, rng.uniform(f_meas[0], f_meas[-1]))
            noisy.append(rng.normal(size=noisy[0].shape))
            keep.append(len(f_meas) - 1)
        order = sorted(keep, key=lambda k: f_meas[k])
        pm = PoseModes(np.arange(1, len(order) + 1), f_meas[order],
                       np.array([noisy[k] for k in order]) if with_shapes else None)
        modes[pose.name] = pm
    return MeasuredData(None, list(poses), sensors, modes)
