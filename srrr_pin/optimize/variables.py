"""Design variables, named as a model file names them, and the model at a new value of one.

A design variable is one number of a model file (docs/model_file.md):

* a scalar parameter: ``E``, ``density``, ``rod_outer_diameter``, ``L_BC``, ... (also written
  ``parameters.E``), or one moment of ``platform_inertia[i]``;
* a number of an effect: ``effects[i].KEY`` (``effects[0].k``: the stiffness of a ``joint_compliance``
  effect, a drive's), or one component ``effects[i].offset[j]``;
* the hybrid robot's arm mount offset ``arm.mount[j]`` (j = 0, 1, 2: u, v, w in m, platform axes).

A value the file leaves out has its default (:class:`~srrr_pin.core.parameters.Parameters`, the effect
family's, :class:`~srrr_pin.arm.loader.ArmSpec`'s).

>>> v = parse_variable("effects[0].k")
>>> (v.kind, v.effect, v.key, v.item)
('effect', 0, 'k', None)
>>> variable_value({"effects": [{"family": "joint_compliance", "joint": "B", "k": 8e4}]}, "effects[0].k")
80000.0
>>> with_value({"arm": {"robot": "ur5"}}, "arm.mount[2]", 0.05)["arm"]["mount"]
[0.0, 0.0, 0.05]
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, fields

from ..core.effects import FAMILY, effect_from_dict
from ..core.parameters import Parameters
from ..errors import ModelFileError

#: Parameters that are one number.
SCALAR_PARAMETERS = tuple(f.name for f in fields(Parameters) if f.name != "platform_inertia")
#: Parameters that are a list of numbers, and their length.
VECTOR_PARAMETERS = {"platform_inertia": 3}

_PARAMETER = re.compile(r"(?:parameters\.)?(?P<key>\w+)(?:\[(?P<item>\d+)\])?")
_EFFECT = re.compile(r"effects\[(?P<effect>\d+)\]\.(?P<key>\w+)(?:\[(?P<item>\d+)\])?")
_ARM = re.compile(r"arm\.mount\[(?P<item>\d+)\]")


@dataclass(frozen=True)
class DesignVariable:
    """One number of a model file.

    Attributes
    ----------
    name : str
        As written: ``'E'``, ``'effects[0].k'``, ``'arm.mount[2]'``.
    kind : {'parameter', 'effect', 'arm_mount'}
    key : str
        The parameter's name, the effect's key, or ``'mount'``.
    effect : int or None
        The index into ``effects`` (an effect's variable).
    item : int or None
        The component of a list value (``platform_inertia``, an effect's ``offset``, the mount).
    """

    name: str
    kind: str
    key: str
    effect: int | None = None
    item: int | None = None


def parse_variable(name: str) -> DesignVariable:
    """The :class:`DesignVariable` that ``name`` denotes.

    Raises
    ------
    ValueError
        A name that is no number of a model file (names the known forms).
    """
    if not isinstance(name, str):
        raise ValueError(f"design variable must be a name (str), got {name!r}")
    m = _ARM.fullmatch(name)
    if m:
        item = int(m["item"])
        if item > 2:
            raise ValueError(f"design variable {name}: arm.mount has three components (u, v, w): index 0..2")
        return DesignVariable(name, "arm_mount", "mount", None, item)
    m = _EFFECT.fullmatch(name)
    if m:
        return DesignVariable(name, "effect", m["key"], int(m["effect"]), None if m["item"] is None else int(m["item"]))
    m = _PARAMETER.fullmatch(name)
    if m and m["key"] in SCALAR_PARAMETERS and m["item"] is None:
        return DesignVariable(name, "parameter", m["key"])
    if m and m["key"] in VECTOR_PARAMETERS and m["item"] is not None:
        item = int(m["item"])
        if item >= VECTOR_PARAMETERS[m["key"]]:
            raise ValueError(f"design variable {name}: {m['key']} has {VECTOR_PARAMETERS[m['key']]} components")
        return DesignVariable(name, "parameter", m["key"], None, item)
    raise ValueError(f"unknown design variable {name!r}: give a parameter ({', '.join(SCALAR_PARAMETERS)}, "
                     "platform_inertia[i]), an effect's number effects[i].KEY (effects[i].offset[j]) or arm.mount[j]")


def _effect_object(obj: dict, v: DesignVariable) -> dict:
    """The effect's JSON object that ``v`` names, with its key checked against the family's schema."""
    effects = obj.get("effects", [])
    if not isinstance(effects, list) or not 0 <= v.effect < len(effects):
        raise ValueError(f"design variable {v.name}: the model has {len(effects) if isinstance(effects, list) else 0} "
                         "effects")
    effect = effects[v.effect]
    family = effect.get("family") if isinstance(effect, dict) else None
    if family not in FAMILY:
        raise ValueError(f"design variable {v.name}: effects[{v.effect}] has no known family")
    kind = FAMILY[family].schema.get(v.key, (None, None))[1]
    wanted = "vec3" if v.item is not None else ("nonneg", "positive")
    if kind is None or (kind != wanted if v.item is not None else kind not in wanted):
        numbers = [k for k, (_, t) in FAMILY[family].schema.items() if t in ("nonneg", "positive", "vec3")]
        raise ValueError(f"design variable {v.name}: {family} has no {'list' if v.item is not None else 'number'} "
                         f"{v.key!r}; its numbers: {', '.join(numbers)}")
    return effect


def variable_value(obj: dict, name) -> float:
    """The value of variable ``name`` (str or :class:`DesignVariable`) in the model file ``obj``, its default if
    the file leaves it out (SI units: the model file's)."""
    v = name if isinstance(name, DesignVariable) else parse_variable(name)
    if v.kind == "parameter":
        value = obj.get("parameters", {}).get(v.key, getattr(Parameters(), v.key))
        return float(value if v.item is None else value[v.item])
    if v.kind == "effect":
        effect = _effect_object(obj, v)
        value = getattr(effect_from_dict(effect, f"effects[{v.effect}]"), v.key)
        if value is None:
            raise ValueError(f"design variable {v.name}: effects[{v.effect}] leaves {v.key} out")
        return float(value if v.item is None else value[v.item])
    from ..arm.loader import ArmSpec

    if "arm" not in obj:
        raise ValueError(f"design variable {v.name}: the model has no arm")
    return float(obj["arm"].get("mount", ArmSpec().mount)[v.item])


def with_value(obj: dict, name, value: float) -> dict:
    """A copy of the model file ``obj`` with variable ``name`` set to ``value`` (``obj`` is left as it was)."""
    v = name if isinstance(name, DesignVariable) else parse_variable(name)
    out = copy.deepcopy(obj)
    value = float(value)
    if v.kind == "parameter":
        params = out.setdefault("parameters", {})
        if v.item is None:
            params[v.key] = value
        else:
            vector = [float(x) for x in params.get(v.key, getattr(Parameters(), v.key))]
            vector[v.item] = value
            params[v.key] = vector
        return out
    if v.kind == "effect":
        effect = _effect_object(out, v)
        if v.item is None:
            effect[v.key] = value
        else:
            vector = [float(x) for x in getattr(effect_from_dict(effect, f"effects[{v.effect}]"), v.key)]
            vector[v.item] = value
            effect[v.key] = vector
        return out
    from ..arm.loader import ArmSpec

    if "arm" not in out:
        raise ValueError(f"design variable {v.name}: the model has no arm")
    mount = [float(x) for x in out["arm"].get("mount", ArmSpec().mount)]
    mount[v.item] = value
    out["arm"]["mount"] = mount
    return out


def model_at(obj: dict, name, value: float, source: str = "model"):
    """The :class:`~srrr_pin.core.model.Model` of the model file ``obj`` with variable ``name`` at ``value``.

    Raises
    ------
    ModelFileError
        The value makes the model file invalid (a value beyond its range, an inner diameter above the outer).
    """
    from ..io.model_file import model_from_dict

    v = name if isinstance(name, DesignVariable) else parse_variable(name)
    try:
        return model_from_dict(with_value(obj, v, value), source)
    except ModelFileError as exc:
        raise ModelFileError(f"{exc} (design variable {v.name} = {value!r})") from None
