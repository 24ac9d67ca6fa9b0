"""Calibration and validation as the commands run them, with their checks: a data folder calibrated into an
output folder (:func:`calibrate_folder`: ``srrr-pin calibrate``, an FRF folder identified first), a model
against measured frequencies at held-out poses (:func:`validate_model`: ``srrr-pin validate``).

The method is :mod:`srrr_pin.calibration`'s; what is here is what a run of it takes around the method: the
option checks (made before the work, messages naming the options as the command line gives them), the
reading of the folders and the writing of the results whole or not at all.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import SrrrPinError

#: What ``validate --out`` writes into its folder.
VALIDATION_OUTPUTS = ("validation.json", "validation.md", "frf_heldout.png")


@dataclass(frozen=True)
class CalibrationRun:
    """What :func:`calibrate_folder` did: the calibration ``result``, the ``summary`` written (summary.json's
    object) and, from an FRF folder, the ``identified`` measured data (else None)."""

    result: object
    summary: dict
    identified: object = None


def calibrate_folder(data_dir, out, families=None, elements: int | None = None, max_effects: int | None = None,
                     folds: int = 4, freq_noise: float | None = None, workers: int | None = None, base=None,
                     band=None, leave_out_nodes=None, identification_pictures: bool = True,
                     progress: bool = True, shape_noise: float | None = None, force: bool = False,
                     source: str | None = None) -> CalibrationRun:
    """Calibrate on the data folder ``data_dir`` (:func:`srrr_pin.calibration.calibrate`), the results written
    to the folder ``out`` whole or not at all.

    ``data_dir`` is a measured-data folder (CSV modes, or UFF modes under ``modes/``) or an FRF folder (with
    ``frf/``): then its modes are identified first (over ``band``, leaving out ``leave_out_nodes``) into
    ``out/identification/``, and the calibration reads what was written there.

    Parameters
    ----------
    families, elements, max_effects, folds, freq_noise, shape_noise, workers
        As :func:`srrr_pin.calibration.calibrate` (``n_folds``, ``freq_noise_pct``, ``shape_noise_pct``);
        ``elements`` default
        ``CALIBRATION_ELEMENTS``, ``max_effects`` ``MAX_EFFECTS``, ``workers`` up to 2.
    base : str or Path, optional
        The base model file (``--model``): its parameters, effects and arm are held in every model; its
        ``priors`` section overrides the family table's priors.
    band, leave_out_nodes, identification_pictures
        For an FRF folder only.
    source : {'frf', 'modes'}, optional
        What to calibrate on, where ``data_dir`` holds both FRFs (``frf/``) and modes (``modes.csv`` or
        ``modes/``): refused as ambiguous without it.
    force : bool
        Replace an ``out`` folder that srrr-pin did not write (:func:`~srrr_pin.io.outputs.check_output_folder`).

    Raises
    ------
    SrrrPinError
        ``workers``, ``elements`` or ``max_effects`` below 1, ``folds`` below 2, ``freq_noise`` not positive,
        ``shape_noise`` not in (0, 100);
        FRF-folder options for a CSV folder; ``out`` that cannot take the result; a base model with joint
        dampers; fewer than two poses; the errors of the readers, the identification and the calibration.
    """
    from ..calibration import CALIBRATION_ELEMENTS, MAX_EFFECTS, calibrate
    from ..calibration.data_checks import check_options
    from ..calibration.report import OUTPUTS
    from ..core.parameters import Parameters
    from ..io.outputs import check_output_folder
    from ..io.uff.dataset58 import is_frf_folder

    workers = workers if workers is not None else min(2, os.cpu_count() or 1)
    elements = CALIBRATION_ELEMENTS if elements is None else elements
    max_effects = MAX_EFFECTS if max_effects is None else max_effects
    check_options(workers, elements, max_effects, folds, freq_noise,  # calibrate's own, before any work
                  shape_noise_pct=shape_noise)
    from_frf = _frf_or_modes(data_dir, source, is_frf_folder(data_dir))
    if not from_frf and (band is not None or leave_out_nodes is not None or not identification_pictures):
        raise SrrrPinError(f"{data_dir}: --band, --leave-out-nodes and --no-identification-pictures are for an "
                           "FRF folder (one with frf/<pose>.uff), and this is a CSV modal-data folder")
    check_output_folder(out, OUTPUTS + (("identification",) if from_frf else ()), force=force,
                        inputs=(("DATA_DIR", data_dir), ("--model", base)))
    params, base_model, priors = Parameters(), None, None
    if base is not None:  # the base model: its parameters, effects and arm; OUT/model.json adds what is found
        from ..io.model_file import load_model, load_priors

        base_model = load_model(base)
        priors = load_priors(base)
        params = base_model.parameters
        check_options(base=base_model, where=str(base))

    def run(measured):
        if len(measured.poses) < 2:
            raise SrrrPinError(f"{data_dir}: {len(measured.poses)} pose: cross-validation needs two poses or "
                               "more")
        return calibrate(measured, families=families, elements=elements, max_effects=max_effects,
                         n_folds=folds, freq_noise_pct=freq_noise, progress=progress, workers=workers,
                         base=base_model, priors=priors, shape_noise_pct=shape_noise)

    if from_frf:  # identify into OUT/identification/, then calibrate on what was written, all in one output
        from ..calibration.report import write_outputs_into
        from ..identification import identify_folder, write_identification
        from ..io.measured import read_measured
        from ..io.outputs import atomic_folder

        identified, id_report = identify_folder(data_dir, band, leave_out_nodes, params)
        with atomic_folder(out) as tmp:
            write_identification(tmp / "identification", identified, id_report, pictures=identification_pictures)
            result = run(read_measured(tmp / "identification", params))
            summary = write_outputs_into(result, tmp, id_report.to_dict(), id_report.identified)
        return CalibrationRun(result, summary, identified)
    from ..calibration.report import write_outputs
    from ..io.modal_data import read_modal_data

    result = run(read_modal_data(data_dir, params))
    return CalibrationRun(result, write_outputs(result, out))


def _frf_or_modes(data_dir, source: str | None, has_frf: bool) -> bool:
    """Whether to calibrate on the FRFs of ``data_dir``: refused, before any work, where it holds FRFs and
    modes both and ``source`` does not say which, or where ``source`` names what it does not hold."""
    data_dir = Path(data_dir)
    modes = [n for n in ("modes.csv", "modes") if (data_dir / n).exists()]
    if source not in (None, "frf", "modes"):
        raise SrrrPinError(f"--from {source!r}: give frf or modes")
    if source is None:
        if has_frf and modes:
            raise SrrrPinError(f"{data_dir}: holds both FRFs (frf/) and modes ({' and '.join(modes)}), and either "
                               "could be calibrated on: say which with --from frf (identify the modes first) or "
                               "--from modes")
        return has_frf
    if source == "frf" and not has_frf:
        raise SrrrPinError(f"--from frf: {data_dir} holds no FRFs (no subfolder frf/ with frf/<pose>.uff)")
    if source == "modes" and not modes:
        raise SrrrPinError(f"--from modes: {data_dir} holds no modes (no modes.csv, no subfolder modes/)")
    return source == "frf"


@dataclass(frozen=True)
class ValidationRun:
    """What :func:`validate_model` did: the poses, the frequency errors (``rows``: label -> Metrics) and,
    with an output folder, what validation.json holds (``summary``, else None)."""

    poses: list
    rows: dict
    summary: dict | None = None


def validate_model(model, poses, modes, out=None, frf=None, sensors=None, reference=None,
                   band=None, force: bool = False) -> ValidationRun:
    """``model`` and the nominal robot against the measured frequencies ``modes`` (a modes file) at the poses
    of the pose file ``poses`` (:func:`srrr_pin.calibration.validation.validate`) and, with the folder ``out``,
    their FRFs at those poses against the measured ones of the FRF folder ``frf``, or else against FRFs
    synthesised from the measured frequencies and damping ratios at the sensors of ``sensors`` for a hammer
    at ``reference`` (``SENSOR:DIR``), written to ``out`` (validation.json, validation.md, frf_heldout.png).

    Raises
    ------
    SrrrPinError
        ``frf``, ``sensors`` or ``reference`` without ``out``; ``out`` that cannot take the result; the errors
        of the readers and of the FRF comparison.
    """
    from ..calibration.validation import validate
    from ..core.frf import parse_reference
    from ..io.measured import read_modes
    from ..io.outputs import check_output_folder
    from ..io.poses import read_poses

    pose_list = read_poses(poses, model.parameters)
    if out is None and (frf is not None or sensors is not None or reference is not None):
        raise SrrrPinError("validate: --frf, --sensors and --ref draw FRFs into --out DIR; give --out")
    if out is not None:
        check_output_folder(out, VALIDATION_OUTPUTS, force=force,
                            inputs=(("--poses", poses), ("--modes", modes), ("--frf", frf), ("--sensors", sensors)))
    measured = read_modes(modes, [p.name for p in pose_list])
    rows = validate(model, pose_list, measured, source=modes)
    if out is None:
        return ValidationRun(pose_list, rows)
    from ..calibration.frf_compare import heldout_frfs, write_heldout

    comparisons = heldout_frfs(model, pose_list, measured, frf, sensors,
                               None if reference is None else parse_reference(reference), band)
    return ValidationRun(pose_list, rows, write_heldout(out, comparisons, rows))
