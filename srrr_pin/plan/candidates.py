"""What a test plan chooses from: reachable poses of the workspace, and sensor places on the robot.

Poses are drawn over the workspace of each foot layout (the feet of ``paper1`` and of ``paper2``): o
within a disc and a height band, the platform tilted (roll, pitch) and turned (yaw).  A drawn pose is
kept only where the inverse kinematics reaches it with every knee (the angle eta_3 between BC and CD)
inside :data:`KNEE_DEG`: a stretched or a folded limb is a singularity of the mechanism, where a small
error of the pose moves the modes a lot.  The joint limits are the project's choice (the spec states
none).  Every rejected pose is reported with its reason.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.kinematics import Pose, limb_angles, named_pose
from ..core.parameters import LIMBS, ROD_NAMES, Parameters
from ..errors import PoseError, SrrrPinError
from ..io.measured import Sensor

#: The knee angle eta_3 (deg) a planned pose keeps to: away from the stretched (0) and the folded (180) limb.
KNEE_DEG = (20.0, 160.0)
#: The foot layouts poses are drawn on: the feet of these named poses.
LAYOUTS = ("paper1", "paper2")
#: Where poses are drawn: o within ``radius`` (m) of the layout's centre, z in ``z_range`` (m), roll and pitch
#: within +-``tilt_deg``, yaw within +-``yaw_deg``.
POSE_RANGES = {"radius": 0.08, "z_range": (0.34, 0.41), "tilt_deg": 8.0, "yaw_deg": 20.0}
#: Positions along each rod of the candidate rod sensors (s from the rod's first-named joint).
ROD_S = (0.25, 0.5, 0.75)
#: Candidate platform sensors (u, v, w in the platform frame, m): the corners and the edges' middles, inside
#: the A joints (at +-0.27).
PLATFORM_UVW = tuple((u, v, 0.0) for u, v in ((0.25, 0.25), (-0.25, 0.25), (-0.25, -0.25), (0.25, -0.25),
                                             (0.25, 0.0), (0.0, 0.25), (-0.25, 0.0), (0.0, -0.25)))


def pose_rejection(pose: Pose, parameters: Parameters | None = None) -> str | None:
    """Why ``pose`` cannot be planned (unreachable, or a knee outside :data:`KNEE_DEG`); None if it can."""
    try:
        angles = limb_angles([pose], parameters)[0]
    except PoseError as exc:
        return str(exc)
    knee = np.degrees(angles[:, 2])
    for limb, k in zip(LIMBS, knee):
        if not KNEE_DEG[0] <= k <= KNEE_DEG[1]:
            return (f"pose {pose.name}, limb {limb}: knee angle {k:.1f} deg, outside {KNEE_DEG[0]:g}-{KNEE_DEG[1]:g} "
                    "deg (near a stretched or folded limb: a singularity)")
    return None


def candidate_poses(n: int, seed: int = 0, parameters: Parameters | None = None, layouts=LAYOUTS,
                    prefix: str = "T", **ranges) -> tuple:
    """``n`` plannable poses drawn over the workspace, alternating the foot ``layouts``.

    Parameters
    ----------
    n : int
        Poses wanted.
    seed : int
        Of the draw: the same seed gives the same poses.
    parameters : Parameters, optional
    layouts : sequence of str
        Named poses whose feet the drawn poses keep.
    prefix : str
        Pose names are ``<prefix><draw number>`` (``T001`` ...), rejected draws included.
    **ranges
        Overrides of :data:`POSE_RANGES`.

    Returns
    -------
    (poses, rejected) : list of Pose, list of dict
        The kept poses, and ``{"pose", "position", "rpy_deg", "layout", "reason"}`` of every rejected draw.
    """
    r = {**POSE_RANGES, **ranges}
    rng = np.random.default_rng(seed)
    bases = [named_pose(name, parameters) for name in layouts]
    kept, rejected, draw = [], [], 0
    while len(kept) < n and draw < 20 * n:
        draw += 1
        base = bases[(draw - 1) % len(bases)]
        radius, angle = r["radius"] * math.sqrt(rng.uniform()), rng.uniform(0.0, 2 * math.pi)
        position = (radius * math.cos(angle), radius * math.sin(angle), rng.uniform(*r["z_range"]))
        rpy = (*rng.uniform(-r["tilt_deg"], r["tilt_deg"], 2), rng.uniform(-r["yaw_deg"], r["yaw_deg"]))
        pose = Pose(f"{prefix}{draw:03d}", tuple(round(float(v), 6) for v in position),
                    tuple(round(float(v), 3) for v in rpy), base.feet)
        reason = pose_rejection(pose, parameters)
        if reason is None:
            kept.append(pose)
        else:
            rejected.append({"pose": pose.name, "position": list(pose.position), "rpy_deg": list(pose.rpy_deg),
                             "layout": layouts[(draw - 1) % len(bases)], "reason": reason})
    return kept, rejected


def candidate_sensors(rod_s=ROD_S, platform_uvw=PLATFORM_UVW, keep=()) -> list:
    """Triaxial sensor places: every rod at ``rod_s``, the platform at ``platform_uvw``.

    ``keep`` (sensors, e.g. the default design's) come first under their own names, and a grid place
    that one of them already takes is not repeated.

    Returns
    -------
    list of Sensor
        Rod sensors are named ``l<limb><rod><100 s>`` (``l2bc50``), platform sensors ``p<u><v>`` in cm
        (``p25m25`` for u = 0.25, v = -0.25).
    """
    def cm(x):
        return f"{'m' if x < 0 else ''}{abs(round(100 * x)):d}"

    grid = [Sensor(f"l{i}{rod.lower()}{round(100 * s):02d}", f"limb{i}.{rod}", float(s))
            for i in LIMBS for rod in ROD_NAMES for s in rod_s]
    grid += [Sensor(f"p{cm(u)}{cm(v)}", "platform", None, (float(u), float(v), float(w))) for u, v, w in platform_uvw]
    return merge_sensors(keep, grid)


def merge_sensors(first, more) -> list:
    """``first``, then those of ``more`` at places none of them takes.

    Raises
    ------
    SrrrPinError
        Two sensors of the result share a name.
    """
    out = list(first)
    taken = {_place(s) for s in out}
    for s in more:
        if _place(s) not in taken:
            out.append(s)
            taken.add(_place(s))
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        repeated = sorted({n for n in names if names.count(n) > 1})
        raise SrrrPinError(f"candidate sensor names must be unique; repeated: {repeated}")
    return out


def _place(sensor: Sensor) -> tuple:
    if sensor.body == "platform" or sensor.body.startswith("arm."):
        return sensor.body, tuple(round(float(v), 9) for v in sensor.uvw)
    return sensor.body, round(float(sensor.s), 9)
