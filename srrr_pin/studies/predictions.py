"""The model's predictions written out, with their checks: what ``srrr-pin modes`` and ``srrr-pin frf`` do,
for a notebook as for the command line.

* :func:`modes_at_poses`: frequencies (and damping ratios) at poses, to a CSV table, or the modes at the
  sensors as UFF 55 (:func:`model_modes_uff`), with the hybrid's tool quantities (:func:`tool_results`);
* :func:`frf_at_pose`: the predicted accelerance at the sensors for a hammer at one of them, to CSV
  (:func:`write_frf_csv`) or UFF 58, with a Bode plot beside it.

Messages name the inputs as the command line gives them (``--out``, ``--sensors``, ``--modes``, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SrrrPinError

#: File suffixes of UFF files.
UFF_SUFFIXES = (".uff", ".unv")
#: File suffixes an FRF is written to.
FRF_SUFFIXES = (".csv",) + UFF_SUFFIXES


def is_uff(path) -> bool:
    """Whether ``path`` names a UFF file (``.uff`` or ``.unv``)."""
    return path is not None and Path(path).suffix.lower() in UFF_SUFFIXES


def sensors_with_nodes(path) -> tuple:
    """The sensors of ``path`` and their UFF node numbers (column ``node``, else 1, 2, ... in file order).

    Raises
    ------
    SrrrPinError
        A file without a sensor; the errors of :func:`srrr_pin.io.uff.files.read_sensor_nodes`.
    """
    from ..io.uff.files import read_sensor_nodes

    sensors, nodes = read_sensor_nodes(path, required=False)
    if not sensors:
        raise SrrrPinError(f"--sensors {path}: no sensors in the file")
    return sensors, nodes


# --------------------------------------------------------------------------- modes


@dataclass(frozen=True)
class ModesResult:
    """What :func:`modes_at_poses` computed: ``rows`` (:func:`~srrr_pin.core.modal.predict`'s, with
    ``damping_ratio`` where the model has damping and ``tool`` with ``tool=True``), the tool report of each
    pose (``tool_texts``, text) and the file written (``written``, or None)."""

    rows: list
    tool_texts: list
    written: Path | None


def model_modes_uff(path, model, pose, sensors, nodes, n_modes: int) -> dict:
    """Write the first ``n_modes`` modes of ``model`` at ``pose`` at ``sensors`` as UFF: units (164, SI),
    the sensors' positions as geometry (2411, node numbers ``nodes``: sensor name -> number) and one dataset
    55 (normal mode, with the model's damping ratios where it has a proportional law) per mode.

    Returns
    -------
    dict
        The row of :func:`~srrr_pin.core.modal.predict`: ``pose``, ``dof``, ``freq_hz``.

    Raises
    ------
    SrrrPinError
        A model with joint dampers: its modes are complex, and UFF 55 of complex modes is not written.
    """
    from ..core.interpolation import sensor_matrix, sensor_positions
    from ..core.modal import compute_modes
    from ..core.model import set_pose
    from ..io.uff.dataset55 import write_modes_uff

    if model.dampers:
        raise SrrrPinError(f"--out {path}: the model has joint dampers, so its modes are complex, and UFF 55 out "
                           "of complex modes is not written (the UFF reader and calibration take real shapes); write "
                           "--out FILE.csv (frequencies and damping ratios), or the real modes of the model without "
                           "joint_dampers")
    data = model.createData()
    set_pose(model, data, pose)
    freq, phi = compute_modes(model, data, n_modes)
    shapes = (sensor_matrix(model, data, sensors) @ phi).T.reshape(n_modes, len(sensors), 3)
    write_modes_uff(path, [nodes[s.name] for s in sensors], sensor_positions(data.geometry, sensors, model), freq,
                    shapes, damping=model.damping_ratios(freq), title="srrr-pin model modes at the sensors",
                    pose=pose.name)
    return {"pose": pose.name, "dof": model.n_dof, "freq_hz": [float(x) for x in freq]}


def tool_results(model, poses, n_modes: int, rows) -> list:
    """The hybrid's tool compliance and modal participation at each pose: added to ``rows`` (one per pose,
    key ``tool``), and the text of each (:func:`~srrr_pin.arm.hybrid.format_tool`).

    Raises
    ------
    SrrrPinError
        A model without an arm.
    """
    from ..arm.hybrid import format_tool, tool_compliance, tool_participation
    from ..core.model import set_pose

    if model.arm is None:
        raise SrrrPinError("--tool: the model has no arm; give a model file with an 'arm' object (--model)")
    data = model.createData()
    texts = []
    for pose, r in zip(poses, rows):
        set_pose(model, data, pose)
        part = tool_participation(model, data, n_modes)
        r["tool"] = {"frame": model.arm.tool, "axes": "tool",
                     "compliance": tool_compliance(model, data).tolist(),
                     "dominant_mode": part.dominant,
                     "translation_share": part.translation_share.tolist(),
                     "rotation_share": part.rotation_share.tolist()}
        texts.append(format_tool(model, data, n_modes))
    return texts


def modes_at_poses(model, poses, n_modes: int = 6, out=None, sensors=None, tool: bool = False,
                   progress: bool = False) -> ModesResult:
    """The first ``n_modes`` frequencies (and damping ratios) of ``model`` at ``poses``, written to ``out``.

    Parameters
    ----------
    model : Model
    poses : str or Path, or sequence of Pose
        A pose file (read with the model's parameters) or the poses.
    n_modes : int
    out : str or Path, optional
        ``FILE.csv``: ``pose,mode,freq_hz`` (:func:`~srrr_pin.io.tables.write_frequency_csv`); ``FILE.uff``
        or ``.unv``: the modes at ``sensors`` (:func:`model_modes_uff`; one pose).
    sensors : str or Path, optional
        A sensors file, for a UFF ``out`` only (optional column ``node``: the UFF node numbers).
    tool : bool
        Also the hybrid's tool quantities (:func:`tool_results`).
    progress : bool
        A progress bar over the poses.

    Raises
    ------
    SrrrPinError
        A UFF ``out`` without ``sensors``, or ``sensors`` without one; ``out`` that is an input, a folder or in
        no folder; ``n_modes`` out of range; ``tool`` without an arm; a UFF ``out`` of several poses or of a
        model with joint dampers; a sensors file without a sensor; the errors of the pose and sensor files.
    """
    from ..core.kinematics import Pose
    from ..core.modal import check_mode_count, predict
    from ..core.model import check_arm_poses
    from ..io.outputs import check_output_file
    from ..io.poses import read_poses
    from ..io.tables import write_frequency_csv

    uff = is_uff(out)
    poses_file = poses if isinstance(poses, (str, Path)) else None
    if poses_file is None:
        poses = [poses] if isinstance(poses, Pose) else list(poses)
    if uff and sensors is None:
        raise SrrrPinError(f"--out {out}: a UFF file holds the modes at the sensors; give --sensors "
                           "sensors.csv (where they are, and their UFF node numbers in a column node)")
    if sensors is not None and not uff:
        raise SrrrPinError("--sensors is used with --out FILE.uff (modes at the sensors) only")
    if out is not None:
        check_output_file(out, inputs=(("--poses", poses_file), ("--sensors", sensors)))
    n_modes = check_mode_count(model, n_modes, "--modes")
    if tool and model.arm is None:
        raise SrrrPinError("--tool: the model has no arm; give a model file with an 'arm' object (--model)")
    if poses_file is not None:
        poses = read_poses(poses_file, model.parameters)
    check_arm_poses(model, poses, str(poses_file) if poses_file is not None else "")
    if uff:
        if len(poses) != 1:
            raise SrrrPinError(f"--out {out}: a UFF file holds the modes of one pose, and "
                               f"{poses_file if poses_file is not None else 'the pose list'} has {len(poses)}; give "
                               "--pose or a pose file of one pose (one run per pose)")
        sensor_list, nodes = sensors_with_nodes(sensors)
        row = model_modes_uff(out, model, poses[0], sensor_list, nodes, n_modes)
        if model.damping is not None:
            row["damping_ratio"] = [float(z) for z in model.damping_ratios(row["freq_hz"])]
        rows = [row]
    else:
        rows = predict(model, poses, n_modes, progress=progress)
    texts = tool_results(model, poses, n_modes, rows) if tool else []
    if out is not None and not uff:
        write_frequency_csv(out, rows)
    return ModesResult(rows, texts, None if out is None else Path(out))


# --------------------------------------------------------------------------- FRFs


@dataclass(frozen=True)
class FrfResult:
    """What :func:`frf_at_pose` computed: the prediction (``pred``), the file (``written``), the Bode plot
    beside it (``picture``) and the band (``band``, Hz)."""

    pred: object
    written: Path
    picture: Path
    band: tuple


def pick_pose(model, pose: str | None = None, poses=None):
    """One pose: ``pose`` of the pose file ``poses`` (which may hold only it), or the named pose ``pose``
    (default ``paper1``).

    Raises
    ------
    SrrrPinError
        No pose ``pose`` in ``poses``; several poses and no ``pose``; an unknown named pose.
    """
    if poses is not None:
        from ..io.poses import read_poses

        found = read_poses(poses, model.parameters)
        if pose is not None:
            found = [p for p in found if p.name == pose]
            if not found:
                raise SrrrPinError(f"--pose {pose}: no such pose in {poses}")
        if len(found) != 1:
            raise SrrrPinError(f"--poses {poses}: {len(found)} poses; pick one with --pose NAME")
        return found[0]
    from ..core.kinematics import NAMED_POSES, named_pose

    name = pose or "paper1"
    if name not in NAMED_POSES:
        raise SrrrPinError(f"--pose {name}: not a named pose ({', '.join(NAMED_POSES)}); give --poses FILE.csv "
                           "to pick a pose of a pose file")
    return named_pose(name, model.parameters)


def write_frf_csv(path, pred) -> Path:
    """``sensor,dof,freq_hz,real,imag`` rows of a :class:`~srrr_pin.core.frf.PredictedFrf`, whole or not at all;
    values as ``repr`` (they read back exactly)."""
    import csv

    from ..io.outputs import atomic_file

    with atomic_file(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sensor", "dof", "freq_hz", "real", "imag"])
        for (sensor, dof), h in zip(pred.channels, pred.frf):
            for f, v in zip(pred.freq_hz, h):
                w.writerow([sensor, dof, repr(float(f)), repr(float(v.real)), repr(float(v.imag))])
    return Path(path)


def frf_at_pose(model, reference, sensors, out, pose: str | None = None, poses=None, band=(5.0, 400.0),
                lines: int = 1581, inputs=()) -> FrfResult:
    """The accelerance of ``model`` at one pose at every direction of ``sensors`` for a hammer at
    ``reference`` (:func:`~srrr_pin.core.frf.predict_frf`), written to ``out`` and a Bode plot beside it.

    Parameters
    ----------
    model : Model
        With damping.
    reference : str or (str, str)
        ``SENSOR:DIR`` (:func:`~srrr_pin.core.frf.parse_reference`) or ``(sensor, dof)``.
    sensors : str or Path
        A sensors file (optional column ``node``: the UFF node numbers, default 1, 2, ...).
    out : str or Path
        ``FILE.csv`` (:func:`write_frf_csv`) or ``FILE.uff`` / ``.unv`` (binary UFF 58); the plot is
        ``out`` with the suffix ``.png``.
    pose, poses
        The pose (:func:`pick_pose`).
    band : (float, float)
        Hz, ``0 < lo < hi``.
    lines : int
        Frequency lines, evenly spaced over ``band``, at least 2.
    inputs : sequence of (str, path)
        ``(option, path)`` of the other files the run reads (the model file), which neither ``out`` nor its
        Bode plot may be.

    Raises
    ------
    SrrrPinError
        A bad reference, ``out`` suffix, band or line count; ``out`` that is a folder, in no folder or an
        input; the errors of :func:`pick_pose`, :func:`sensors_with_nodes` and
        :func:`~srrr_pin.core.frf.predict_frf` (a model without damping, an unknown reference sensor).
    """
    from ..core.frf import check_damped, parse_reference, plot_bode, predict_frf
    from ..core.memory import check_frf_memory
    from ..io.outputs import check_output_file
    from ..io.uff.dataset58 import write_frf_uff

    ref = parse_reference(reference)
    out = Path(out)
    if out.suffix.lower() not in FRF_SUFFIXES:
        raise SrrrPinError(f"--out {out}: give FILE.csv (sensor,dof,freq_hz,real,imag) or FILE.uff")
    read = (("--sensors", sensors), ("--poses", poses if isinstance(poses, (str, Path)) else None), *inputs)
    check_output_file(out, inputs=read)
    check_output_file(out.with_suffix(".png"), f"--out {out} (its Bode plot)", inputs=read)
    lo, hi = band
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise SrrrPinError(f"--band must be two finite frequencies 0 < LO < HI in Hz, got {lo:g} {hi:g}")
    if lines < 2:
        raise SrrrPinError(f"--lines must be >= 2, got {lines}")
    check_damped(model)  # before the pose and the sensors are read
    the_pose = pick_pose(model, pose, poses)
    sensor_list, nodes = sensors_with_nodes(sensors)
    check_frf_memory(lines, 3 * len(sensor_list))
    pred = predict_frf(model, the_pose, sensor_list, ref, np.linspace(lo, hi, lines))
    if is_uff(out):
        write_frf_uff(out, nodes, pred.freq_hz, pred.frf, pred.channels, ref, title="srrr-pin predicted accelerance",
                      pose=the_pose.name)
    else:
        write_frf_csv(out, pred)
    picture = out.with_suffix(".png")
    plot_bode(pred, picture)
    return FrfResult(pred, out, picture, (lo, hi))
