"""Model files: parameters, elements per rod, mass matrix, effects and the hybrid robot's arm as one JSON object."""

from __future__ import annotations

import json
from pathlib import Path

from ..core.effects import effect_from_dict, priors_from_dict
from ..core.model import Model, build_model
from ..core.parameters import parameters_from_dict
from ..errors import MemoryLimitError, ModelFileError
from .tables import read_json

MODEL_FILE_KEYS = ("parameters", "elements_per_rod", "mass", "effects", "arm", "damping", "priors")


def model_from_dict(obj: dict, source: str = "model", elements_per_rod: int | None = None,
                    mass: str | None = None) -> Model:
    """A model from the JSON object of a model file.

    ``elements_per_rod`` / ``mass``, when given, override the file (the CLI's flags).
    """
    if not isinstance(obj, dict):
        raise ModelFileError(f"{source}: must be a JSON object with keys {list(MODEL_FILE_KEYS)}")
    unknown = sorted(set(obj) - set(MODEL_FILE_KEYS))
    if unknown:
        raise ModelFileError(f"{source}: unknown key(s) {unknown}; allowed: {list(MODEL_FILE_KEYS)}")
    params = parameters_from_dict(obj.get("parameters", {}), f"{source}: parameters")
    priors_from_dict(obj.get("priors", {}), f"{source}: priors")  # checked here; calibration reads it (load_priors)
    effects_obj = obj.get("effects", [])
    if not isinstance(effects_obj, list):
        raise ModelFileError(f"{source}: effects must be a list")
    effects = [effect_from_dict(e, f"{source}: effects[{i}]") for i, e in enumerate(effects_obj)]
    arm = None
    if "arm" in obj:
        from ..arm.loader import arm_from_dict

        try:
            arm = arm_from_dict(obj["arm"])
        except ModelFileError as exc:
            raise ModelFileError(f"{source}: {exc}") from None
    damping, dampers = None, ()
    if "damping" in obj:
        from ..core.damping import parse_damping

        damping, dampers = parse_damping(obj["damping"], f"{source}: damping")
    _check_material(params, effects, source)
    t = elements_per_rod if elements_per_rod is not None else obj.get("elements_per_rod", 10)
    m = mass if mass is not None else obj.get("mass", "consistent")
    try:
        return build_model(params, effects, t, m, arm=arm, damping=damping, dampers=dampers)
    except ModelFileError as exc:
        raise ModelFileError(f"{source}: {exc}") from None
    except MemoryLimitError as exc:
        raise MemoryLimitError(f"{source}: {exc}", exc.need, exc.available) from None


def _check_material(params, effects, source: str) -> None:
    """Warn where the rods' E / density, with a ``material`` effect's factors, is no structural metal's."""
    from ..core.effects import Material
    from ..core.ranges import check_specific_modulus

    E, density = params.E, params.density
    for e in effects:
        if isinstance(e, Material):
            E, density = E * e.E_factor, density * e.density_factor
    check_specific_modulus(E, density, source, stacklevel=4)


def load_priors(path) -> dict:
    """The ``priors`` section of a model file (:func:`~srrr_pin.core.effects.priors_from_dict`; empty without one)."""
    path = Path(path)
    obj = read_json(path, ModelFileError)
    return priors_from_dict(obj.get("priors", {}) if isinstance(obj, dict) else {}, f"{path}: priors")


def load_model(path, elements_per_rod: int | None = None, mass: str | None = None) -> Model:
    """Load a model file (``--model FILE.json``)."""
    path = Path(path)
    obj = read_json(path, ModelFileError)
    return model_from_dict(obj, str(path), elements_per_rod, mass)


def make_model(path=None, elements_per_rod: int | None = None, mass: str | None = None) -> Model:
    """The model of the model file ``path`` (:func:`load_model`), or without one the stated robot with
    ``elements_per_rod`` (default 10) and ``mass`` (default ``'consistent'``): what ``--model``, ``--elements``
    and ``--mass`` select."""
    if path is not None:
        return load_model(path, elements_per_rod, mass)
    return build_model(elements_per_rod=10 if elements_per_rod is None else elements_per_rod,
                       mass=mass or "consistent")


def write_urdf(path, model: Model | None = None, flag: str = "--out") -> Path:
    """Write the generated URDF of ``model`` (default: the stated 4SRRR) to ``path``, whole or not at all: the
    4SRRR's, with the arm's links and joints when ``model`` has an arm
    (:func:`srrr_pin.arm.urdf.model_urdf_string`).

    Raises
    ------
    SrrrPinError
        ``path`` is a folder, or its folder does not exist (:func:`~srrr_pin.io.outputs.check_output_file`;
        ``flag`` names it).
    """
    from ..arm.urdf import model_urdf_string
    from .outputs import atomic_file, check_output_file

    path = check_output_file(path, flag)
    text = model_urdf_string(model)
    with atomic_file(path) as tmp:
        tmp.write_text(text)
    return path


def save_model(model: Model, path) -> Path:
    """Write ``model`` as a model file."""
    path = Path(path)
    path.write_text(json.dumps(model.to_dict(), indent=2) + "\n")
    return path
