"""Errors raised on bad input. Each names where the problem is (file, row, column, pose, limb).

And :func:`check_records`, the check of a list of records (a model file's ``joint_dampers``, a study's
``designs``) that raises them: here, below every layer that reads input (the core included).
"""


class SrrrPinError(ValueError):
    """Base class of every input error of srrr-pin."""


class PoseError(SrrrPinError):
    """A pose that cannot be set up: unreachable foot, degenerate geometry.

    Attributes
    ----------
    pose : str
        Pose id.
    limb : int or None
        Limb 1..4 at fault, when one is.
    """

    def __init__(self, message: str, pose: str = "", limb: int | None = None):
        super().__init__(message)
        self.pose = pose
        self.limb = limb


class DataFormatError(SrrrPinError):
    """A malformed data file: missing or extra column, bad value, duplicated id.

    Attributes
    ----------
    path : str
        File at fault.
    row : int or None
        1-based line number in the file (the header is line 1).
    column : str or None
        Column name.
    """

    def __init__(self, message: str, path: str = "", row: int | None = None, column: str | None = None):
        where = str(path)
        if row is not None:
            where += f", row {row}"
        if column is not None:
            where += f", column '{column}'"
        super().__init__(f"{where}: {message}" if where else message)
        self.path = str(path)
        self.row = row
        self.column = column


class ModelFileError(SrrrPinError):
    """A bad model description: unknown effect family or key, negative stiffness or mass."""


class MemoryLimitError(SrrrPinError):
    """A model or an eigen solve that would need more memory than is available.

    Attributes
    ----------
    need : int or None
        Bytes it would need (the least of the ways to do it).
    available : int or None
        Bytes available.
    """

    def __init__(self, message: str, need: int | None = None, available: int | None = None):
        super().__init__(message)
        self.need = need
        self.available = available


class MechanismWarning(UserWarning):
    """A model with a mechanism: a mode of zero or near-zero frequency (a motion that strains nothing).

    Attributes
    ----------
    mechanisms : list of dict
        :func:`srrr_pin.core.modal.find_mechanisms` records.
    """

    def __init__(self, message: str, mechanisms=()):
        super().__init__(message)
        self.mechanisms = list(mechanisms)


class IdentificationError(SrrrPinError):
    """Modal identification from FRFs that cannot be done as asked: a bad FRF set or band, a requested
    pole with no stable pole near it, a pole that LSFD would not receive as it was selected.

    Attributes
    ----------
    pose : str
        Pose id, when one is at fault.
    """

    def __init__(self, message: str, pose: str = ""):
        super().__init__(f"pose {pose}: {message}" if pose else message)
        self.pose = pose


class OddValueWarning(UserWarning):
    """A model-file value inside its physical range but odd for this robot (a steel-stiff aluminium), or a
    solution whose round-off error is large (:mod:`srrr_pin.core.ranges`): the value is used as given."""


class ImplausibleInertiaWarning(UserWarning):
    """A URDF link inertia that no rigid body of its size can have (the values are used as shipped)."""


def check_records(value, allowed, required, where: str, error, item: str | None = None) -> list:
    """Check that ``value`` is a non-empty list of objects (dicts) with known keys and the required ones.

    Parameters
    ----------
    value : object
        What the file gave, e.g. a model file's ``joint_dampers`` list.
    allowed : sequence of str
        Every key an item may have (named, in this order, in the error).
    required : sequence of str
        Keys every item must have (a subset of ``allowed``), checked in this order.
    where : str
        The list's place in the input, e.g. ``"joint_dampers"``; item ``i`` is named ``where[i]``.
    error : type
        The exception class to raise, e.g. ``ModelFileError`` or ``SweepSpecError``.
    item : str, optional
        How an item looks (keys, values, units), for the messages; default: the allowed and required keys.

    Returns
    -------
    list of dict
        ``value`` itself (the items are not copied).

    Raises
    ------
    error
        Not a list or empty; ``where[i]`` not an object, with unknown keys (named, with the allowed ones) or
        without a required key (named).

    Examples
    --------
    >>> check_records([{"joint": "B", "c": 5.0}, {"joint": "C", "k": 1.0}], ("joint", "limb", "c"), ("joint", "c"),
    ...               "joint_dampers", ValueError)
    Traceback (most recent call last):
    ...
    ValueError: joint_dampers[1]: unknown key(s) ['k']; allowed: ['joint', 'limb', 'c']
    """
    if item is None:
        item = f"an object with keys {list(allowed)} (required: {list(required)})"
    if not isinstance(value, list) or not value:
        raise error(f"{where}: must be a non-empty list, each item {item}; got {value!r}")
    for i, d in enumerate(value):
        at = f"{where}[{i}]"
        if not isinstance(d, dict):
            raise error(f"{at}: must be {item}, got {d!r}")
        unknown = sorted(set(d) - set(allowed))
        if unknown:
            raise error(f"{at}: unknown key(s) {unknown}; allowed: {list(allowed)}")
        missing = [k for k in required if k not in d]
        if missing:
            raise error(f"{at}: needs key {missing[0]!r} (required: {list(required)})")
    return value
