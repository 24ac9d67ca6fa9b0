"""The base model of a calibration: what every model holds besides the effects identified."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.model import build_model


@dataclass(frozen=True)
class Base:
    """What every model of a calibration holds besides its parameters and the effects identified.

    The base model of ``srrr-pin calibrate --model BASE.json``: its effects (held, not
    identified) and the hybrid robot's arm (:class:`~srrr_pin.arm.ArmModel`, or None).
    """

    effects: tuple = ()
    arm: object = None

    @classmethod
    def of(cls, model) -> Base:
        """The base of a :class:`~srrr_pin.core.model.Model` (None: nothing)."""
        if model is None:
            return cls()
        return cls(tuple(model.effects), getattr(model, "arm", None))

    def build(self, parameters, effects, elements: int, mass: str = "consistent", damping=None):
        """The model with the base's effects, then ``effects``, and its arm (and ``damping``, if given)."""
        return build_model(parameters, self.effects + tuple(effects), elements, mass, arm=self.arm, damping=damping)


#: No base model: the 4SRRR with the stated parameters only.
NO_BASE = Base()
