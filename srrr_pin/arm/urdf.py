"""One URDF of the whole hybrid robot: the generated 4SRRR with the arm on its platform.

The text is :func:`srrr_pin.core.urdf.urdf_string` up to its closing ``</robot>``
(byte for byte), then the arm:

* every ``link`` and ``joint`` of the arm's URDF, renamed ``arm.<name>`` (links,
  joints, the parent/child/mimic references) and otherwise copied as written, so
  masses, inertias, origins, axes and limits are the arm's own text;
* a fixed joint :data:`MOUNT_JOINT` from ``platform`` to the arm's root link
  (``arm.world`` for the URs) at ``mount`` in platform axes, no rotation: the root
  frame is the platform frame moved by ``mount`` (conventions.md, 'The hybrid robot');
* mesh file names made absolute paths (plain paths, no scheme), which Pinocchio and
  yourdfpy both load without package directories: ``package://<pkg>/<rest>`` is
  resolved to example-robot-data's share folder for ``example-robot-data``, else
  to the nearest folder named ``<pkg>`` above the arm's URDF; ``file://`` and
  relative names are taken relative to the arm's URDF.  A mesh that is not there is
  an error naming it (no visual is silently left out);
* robot-level ``material`` definitions, renamed ``arm.<name>`` as the visuals'
  references are.  ``transmission``, ``gazebo`` and other elements (ROS control
  and simulation, no geometry or inertia) are not carried; the text says so in a comment.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

from ..core.urdf import urdf_string
from ..errors import ModelFileError
from .loader import example_robot_data_dir

#: Prefix of the arm's link, joint and material names in the hybrid URDF.
ARM_PREFIX = "arm."
#: The fixed joint placing the arm's root link on the platform.
MOUNT_JOINT = "arm_mount"
#: Top-level elements of the arm's URDF that the hybrid URDF carries.
CARRIED = ("link", "joint", "material")


def _fmt(x: float) -> str:
    return repr(float(x))


def resolve_mesh(filename: str, urdf: Path) -> Path:
    """The absolute path of a mesh ``filename`` of the URDF file ``urdf`` (see the module text).

    Raises
    ------
    ModelFileError
        The package or the file is not found (names the mesh and the URDF).
    """
    urdf = Path(urdf).resolve()
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://"):].partition("/")
        roots = []
        if package == "example-robot-data":
            roots.append(example_robot_data_dir().parent)
        roots += [d for d in urdf.parents if d.name == package]
        for root in roots:
            path = root / rest
            if path.is_file():
                return path
        raise ModelFileError(f"arm URDF {urdf}: mesh {filename} not found (package {package!r}: looked in "
                             f"{', '.join(map(str, roots)) or 'no folder of that name above the URDF'})")
    name = filename[len("file://"):] if filename.startswith("file://") else filename
    path = Path(name) if Path(name).is_absolute() else urdf.parent / name
    if not path.is_file():
        raise ModelFileError(f"arm URDF {urdf}: mesh {filename} not found ({path} does not exist)")
    return path.resolve()


def arm_elements(urdf: Path, prefix: str = ARM_PREFIX) -> tuple:
    """The arm's URDF as renamed elements: (list of ``link``/``joint``/``material`` elements, root link name).

    Names (and the references to them) get ``prefix``; mesh file names become
    absolute paths (:func:`resolve_mesh`).  The root link is the one link that is
    no joint's child (renamed).

    Raises
    ------
    ModelFileError
        Unreadable XML, not one root link, a missing mesh.
    """
    urdf = Path(urdf)
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelFileError(f"arm: cannot read URDF {urdf}: {exc}") from None
    out = [copy.deepcopy(el) for el in root if el.tag in CARRIED]
    links = [el.get("name") for el in out if el.tag == "link"]
    children = {j.find("child").get("link") for j in out if j.tag == "joint" and j.find("child") is not None}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ModelFileError(f"arm URDF {urdf}: needs exactly one root link (a link that is no joint's child), "
                             f"found {len(roots)}: {', '.join(roots) or 'none'}")
    for el in out:
        el.set("name", prefix + el.get("name"))
        for ref, attr in (("parent", "link"), ("child", "link"), ("mimic", "joint")):
            for sub in el.findall(ref):
                sub.set(attr, prefix + sub.get(attr))
        for material in el.iter("material"):
            if material is not el and material.get("name") is not None:
                material.set("name", prefix + material.get("name"))
        for mesh in el.iter("mesh"):
            mesh.set("filename", str(resolve_mesh(mesh.get("filename", ""), urdf)))
    return out, prefix + roots[0]


def hybrid_urdf_string(parameters, arm) -> str:
    """The URDF text of the hybrid robot: the 4SRRR of ``parameters`` and ``arm`` on its platform.

    Parameters
    ----------
    parameters : Parameters or None
        The 4SRRR's parameters (None: the stated ones).
    arm : ArmModel or ArmSpec
        The arm: its URDF (``arm.urdf``, or the spec's robot) and ``spec.mount``
        (m, platform axes).

    Returns
    -------
    str
        The 4SRRR text of :func:`~srrr_pin.core.urdf.urdf_string` unchanged up to its
        closing tag, then the arm's links and joints named ``arm.<name>`` and the
        fixed joint :data:`MOUNT_JOINT`.
    """
    from .loader import arm_urdf_path

    spec = getattr(arm, "spec", arm)
    path = Path(getattr(arm, "urdf", None) or arm_urdf_path(spec.robot))
    elements, root = arm_elements(path)
    base = urdf_string(parameters)
    closing = "</robot>\n"  # the 4SRRR text ends with it
    u, v, w = spec.mount
    out = [base[:-len(closing)],
           f"  <!-- the arm {spec.robot} ({path.resolve()}), names prefixed {ARM_PREFIX!r}, meshes as absolute "
           "paths; its transmission and gazebo elements are not carried -->\n",
           f'  <joint name="{MOUNT_JOINT}" type="fixed">\n'
           f'    <parent link="platform"/>\n    <child link="{root}"/>\n'
           f'    <origin xyz="{_fmt(u)} {_fmt(v)} {_fmt(w)}" rpy="0 0 0"/>\n'
           "  </joint>\n"]
    for el in elements:
        el.tail = None
        ET.indent(el, space="  ", level=1)
        out.append("  " + ET.tostring(el, encoding="unicode").rstrip() + "\n")
    out.append(closing)
    return "".join(out)


def model_urdf_string(model=None) -> str:
    """The URDF of a model: :func:`hybrid_urdf_string` with an arm, else the 4SRRR's :func:`urdf_string`.

    ``model`` None: the 4SRRR of the stated parameters.
    """
    if model is None:
        return urdf_string()
    if model.arm is None:
        return urdf_string(model.parameters)
    return hybrid_urdf_string(model.parameters, model.arm)
