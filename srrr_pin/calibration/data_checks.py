"""The data checks before a search: the calibration's arguments, the same robot, the modes that pair with none.

Run on the nominal model: data that it does not describe at all are refused
(:func:`check_same_robot`); measured modes whose shape resembles no mode of it are set
aside (:func:`find_unpaired`) and, after the search, compared with the calibrated model
(:func:`recheck_unpaired`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.effects import validate_effects
from ..core.model import check_arm_poses
from ..core.parameters import Parameters
from ..correlation.pairing import UNPAIRED_MAC, group_macs, model_groups, unpaired_modes
from ..errors import DataFormatError, ModelFileError, SrrrPinError
from .base import NO_BASE, Base
from .candidates import Spec, candidate_library, flat
from .evaluator import Evaluator

#: Data whose frequencies lie a median factor beyond this from the nearest nominal model frequency are not
#: of the robot the model describes (:func:`check_same_robot`): a unit slip (kHz as Hz), another robot.  The
#: candidates' strongest effects (a 50 kg payload, the softest joint springs) move a mode by a factor of 3 at most.
SAME_ROBOT_FACTOR = 10.0


def check_options(workers: int = 1, elements: int = 1, max_effects: int = 1, n_folds: int = 2,
                  freq_noise_pct: float | None = None, base=None, where: str = "",
                  shape_noise_pct: float | None = None) -> None:
    """The calibration's options, before any work (the messages name them as the command line does).

    Raises
    ------
    SrrrPinError
        ``workers``, ``elements`` or ``max_effects`` below 1, ``n_folds`` below 2, ``freq_noise_pct``
        or ``shape_noise_pct`` not a positive number, a base model with joint dampers (``where``: its file).
    """
    if workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {workers}")
    if elements < 1:
        raise SrrrPinError(f"--elements must be >= 1, got {elements}")
    if max_effects < 1:
        raise SrrrPinError(f"--max-effects must be >= 1, got {max_effects}")
    if n_folds < 2:  # one fold would score the fit on its own poses and call it cross-validated
        raise SrrrPinError(f"--folds must be >= 2 (cross-validation leaves poses out), got {n_folds}")
    if freq_noise_pct is not None and not (math.isfinite(freq_noise_pct) and freq_noise_pct > 0):
        raise SrrrPinError(f"--freq-noise must be a positive percentage, got {freq_noise_pct}")
    if shape_noise_pct is not None and not (math.isfinite(shape_noise_pct) and 0 < shape_noise_pct < 100):
        raise SrrrPinError(f"--shape-noise must be a percentage in (0, 100) of each shape's largest entry, got "
                           f"{shape_noise_pct}")
    if base is not None and getattr(base, "dampers", None):
        raise SrrrPinError(f"--model {where or 'BASE'}: a base model with joint dampers is not supported by "
                           "calibrate (it fits undamped frequencies and a Rayleigh law); remove 'joint_dampers'")


def check_arguments(measured, n_folds: int, parameters, base, families) -> tuple:
    """The nominal parameters and the :class:`~srrr_pin.calibration.base.Base` of a calibration, its
    arguments checked.

    Raises
    ------
    SrrrPinError
        Fewer than two folds or poses; both parameters and a base model given; the arm's family
        asked for without an arm.
    """
    if n_folds < 2 or len(measured.poses) < 2:
        raise SrrrPinError(f"cross-validation leaves poses out: it needs two folds or more (got {n_folds}) and two "
                           f"poses or more (got {len(measured.poses)})")
    if base is not None:
        if parameters is not None and parameters != base.parameters:
            raise SrrrPinError("calibrate: give the nominal parameters or a base model, not both")
        parameters = base.parameters
    base = Base.of(base)
    check_arm_poses(base, measured.poses, "" if measured.path is None else str(Path(measured.path) / "poses.csv"))
    if families is not None and "arm_joint_compliance" in families and base.arm is None:
        raise SrrrPinError("family arm_joint_compliance: the model has no arm; give a base model with an 'arm' "
                           "object (calibrate --model BASE.json)")
    return parameters or Parameters(), base


def library_for(measured, families, base: Base, priors=None) -> list:
    """The candidates of ``families`` (default: all) at the data's sensors, less those where the base has an effect;
    ``priors`` override the family table's (a model file's ``priors`` section)."""
    return [c for c in candidate_library(families, measured.sensors, base.arm, priors) if not _clashes(base, c)]


def _clashes(base: Base, candidate) -> bool:
    """Whether ``candidate`` sits where an effect of the base model already is (same joint, foot, family)."""
    if not base.effects:
        return False
    try:
        validate_effects(base.effects + flat((candidate.template,)))
    except ModelFileError:
        return True
    return False


def nominal_states(measured, parameters, elements: int, base: Base = NO_BASE) -> tuple:
    """The nominal model at every measured pose: (evaluator, pose -> full eigen solution)."""
    with threadpool_limits(1):
        ev = Evaluator(measured, Spec(), parameters, elements, base=base)
        return ev, ev.modal(np.zeros(0))


def frequency_mismatch(measured, nominal) -> tuple:
    """How far the measured frequencies lie from the nominal model's, mode by mode.

    Each measured frequency against the nearest of the model modes it may be paired with
    (:func:`~srrr_pin.calibration.evaluator.modes_to_pair`), as a factor.

    Returns
    -------
    median : float
        Median over the measured modes of max(f / f_model, f_model / f) (1: on a model mode).
    example : str
        The first pose's measured and model frequency ranges, for a message.
    """
    ev, states = nominal
    factors, example = [], ""
    for name, w in ev.poses.items():
        f_model = states[name].f[:w.n_model]
        log_ratio = np.log(w.freq[:, None] / np.maximum(f_model[None, :], 1e-300))
        factors.extend(np.exp(np.min(np.abs(log_ratio), axis=1)))
        if not example:
            example = (f"pose {name}: measured {w.freq.min():.4g}..{w.freq.max():.4g} Hz, the model's first "
                       f"{w.n_model} modes {f_model.min():.4g}..{f_model.max():.4g} Hz")
    return float(np.median(factors)), example


def check_same_robot(measured, nominal) -> None:
    """Refuse data that the nominal model does not describe at all, before the search.

    Two signs: the measured frequencies lie more than :data:`SAME_ROBOT_FACTOR` from the nearest
    model frequency for most modes (median; a unit slip such as kHz as Hz, or another robot), or
    no measured shape resembles any model mode (every one unpaired, :func:`find_unpaired`).
    Any effect the candidates can supply moves frequencies by far less than that factor.

    Raises
    ------
    DataFormatError
        Naming the data folder and what was found.
    """
    median, example = frequency_mismatch(measured, nominal)
    where = measured.path or ""
    if median > SAME_ROBOT_FACTOR:
        raise DataFormatError(f"the data and the model do not describe the same robot: the measured frequencies lie "
                              f"a median factor {median:.3g} from the nearest model frequency ({example}); "
                              "check the unit of freq_hz (Hz) and the nominal parameters (--model)", where)
    if measured.has_shapes:
        unpaired = find_unpaired(measured, None, None, nominal=nominal)
        with_shapes = sum(int(np.any(~np.isnan(pm.shapes.reshape(len(pm.labels), -1)), axis=1).sum())
                          for pm in measured.modes.values() if pm.shapes is not None)
        if with_shapes and len(unpaired) == with_shapes:
            raise DataFormatError(f"the data and the model do not describe the same robot: no measured shape "
                                  f"resembles a mode of the model (best MAC < {UNPAIRED_MAC:g} for all "
                                  f"{with_shapes} measured modes with shapes); check sensors.csv (bodies, "
                                  "positions) and the axes of shapes.csv", where)


def recheck_unpaired(unpaired, measured, selected, parameters, elements: int, base: Base = NO_BASE) -> None:
    """Add to each unpaired mode its best MAC against the calibrated model (``calibrated_best_mac``).

    A mode left out because the nominal robot has nothing like it may be a mode of the
    real robot that the nominal model lacks (an elastic platform's): against the
    calibrated model it then pairs (MAC >= :data:`~srrr_pin.calibration.verdict.REPAIRED_MAC`), and the
    verdict says so.
    It stays out of the fit either way.
    """
    ev = Evaluator(measured, selected.spec, parameters, elements, x_ref=selected.x, base=base)
    states = ev.modal(selected.x)
    for u in unpaired:
        w, st = ev.poses[u["pose"]], states[u["pose"]]
        K = w.n_model
        macs = group_macs(w.shapes[u["index"]:u["index"] + 1], st.A[:, :K], model_groups(st.f[:K]))
        u["calibrated_best_mac"] = float(np.nanmax(macs))


def find_unpaired(measured, parameters, elements: int, mac_min: float = UNPAIRED_MAC, nominal=None,
                  base: Base = NO_BASE) -> list:
    """Measured modes whose shape resembles no mode of the nominal robot (a local resonance of a cable or a
    bracket): they are reported and left out of the fit, never forced onto a model mode.

    Judged on the shapes alone (MAC against every model group, :func:`~srrr_pin.correlation.pairing.unpaired_modes`),
    so that the frequency errors of a far-off nominal robot do not count; data without shapes have none.

    ``nominal``: :func:`nominal_states`, when already computed.

    Returns
    -------
    list of dict
        ``{"pose", "mode" (label), "index" (0-based), "freq_hz", "best_mac"}``.
    """
    if not measured.has_shapes:
        return []
    ev, states = nominal or nominal_states(measured, parameters, elements, base)
    out = []
    for name, w in ev.poses.items():
        if w.shapes is None:
            continue
        st, K = states[name], w.n_model
        for j, best in unpaired_modes(w.shapes, st.A[:, :K], st.f[:K], mac_min, meas_freq=w.freq):
            out.append({"pose": name, "mode": int(measured.modes[name].labels[j]), "index": j,
                        "freq_hz": float(w.freq[j]), "best_mac": best})
    return out



def without_unpaired(measured, unpaired):
    """The measured data less the modes of ``unpaired`` (:func:`find_unpaired`)."""
    if not unpaired:
        return measured
    drop = {}
    for u in unpaired:
        drop.setdefault(u["pose"], []).append(u["index"])
    return measured.without_modes(drop)
