"""Where an arm comes from: the packaged RA605, example-robot-data arms, or any URDF/MJCF file.

:func:`robot_source` turns the user's ``[robot] model`` (``ra605``, ``ur5``,
``ur10``, ``panda`` or a path) into a :class:`RobotSource`: the model text
that BOTH engines read (MuJoCo as the true plant, Pinocchio as the nominal
model), so that they cannot describe different arms.

URDF files are prepared before either engine sees them:

* ``<visual>`` and ``<collision>`` elements are removed: the arm runs
  without contacts, and MuJoCo cannot resolve ``package://`` mesh paths;
* ``continuous`` joints become ``revolute`` with limits +-2 pi (Pinocchio
  would otherwise give them two position coordinates, cos and sin);
* a link inertia MuJoCo refuses (not positive definite, or violating the
  triangle inequality of its principal moments) is named and refused, or
  with ``balance_inertia`` replaced in the text both engines read by the
  isotropic inertia of the same trace (MuJoCo's ``balanceinertia`` rule),
  at least that of a solid sphere of radius :data:`BALANCE_MIN_RADIUS_M`
  of the link's mass;
* a ``<mujoco><compiler>`` element keeps every body (``fusestatic`` off),
  takes the inertials as written (``balanceinertia`` off) and drops visuals.

Locking joints (fingers, other branches) is done by the loader in both
engines (:mod:`ctilc_runtime.sim.robot.chain`); :attr:`RobotSource.locked_joints`
holds those a builtin arm always locks and those given with ``lock``.
The serial-chain check (revolute joints only, one chain from the base to
the tool) is :func:`check_serial_chain`, run on the compiled MuJoCo model.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib import metadata, resources
from pathlib import Path

import mujoco
import numpy as np

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["BUILTIN_ROBOTS", "RobotSource", "robot_source", "prepare_urdf", "check_serial_chain",
           "check_independent_joints", "example_robot_data_dir", "BALANCE_MIN_RADIUS_M"]

#: Builtin arms: name -> (package-relative file, joints locked because they are not arm joints).
BUILTIN_ROBOTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "ra605": ("ra605.xml", ()),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", ()),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", ()),
    "panda": ("panda_description/urdf/panda.urdf", ("panda_finger_joint1", "panda_finger_joint2")),
}
_MAX_FILE_BYTES = 16 * 2 ** 20
#: A balanced point mass gets at least the inertia of a solid sphere of this radius (m) and of its mass.
BALANCE_MIN_RADIUS_M = 0.01


@dataclass(frozen=True)
class RobotSource:
    """The model text both engines read.

    Attributes
    ----------
    name : str
        ``ra605``, ``ur5``, ``ur10``, ``panda`` or the file path given.
    path : pathlib.Path
        The file the text was read from.
    format : str
        ``"mjcf"`` or ``"urdf"``.
    text : str
        The (prepared, for URDF) model text.
    locked_joints : tuple of str
        Joints made fixed before compiling.
    effort_limits_nm : dict
        URDF ``<limit effort>`` per joint name (N m; MuJoCo's URDF import
        does not carry it), empty for MJCF.
    """

    name: str
    path: Path
    format: str
    text: str
    locked_joints: tuple[str, ...] = ()
    effort_limits_nm: dict = field(default_factory=dict)

    @property
    def builtin(self) -> bool:
        """True for the arms shipped with ctilc or example-robot-data."""
        return self.name in BUILTIN_ROBOTS


def example_robot_data_dir() -> Path:
    """The ``robots`` folder installed by the ``example-robot-data`` wheel (files only, no network)."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise InvalidParameter("robot.model: the example-robot-data package is not installed "
                               "(pip install example-robot-data)") from None
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise InvalidParameter(f"robot.model: example-robot-data has no robots folder at {str(path)!r}")
    return path


def _read(path: Path, key: str) -> str:
    from ctilc_runtime.output.files import read_regular

    if not path.exists():
        raise InvalidParameter(f"{key}: expected an existing MJCF file or URDF file, got {str(path)!r}")
    if path.is_dir():
        raise InvalidParameter(f"{key}: expected an MJCF file or URDF file, got the folder {str(path)!r}")
    raw = read_regular(path, what=key, max_bytes=_MAX_FILE_BYTES, follow_links=True)   # no FIFO, no device
    try:
        return raw.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise InvalidParameter(f"{key}: expected a UTF-8 text file, got undecodable bytes in {str(path)!r} "
                               f"at byte {exc.start}") from None


def _format_of(text: str, path: Path, key: str) -> str:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InvalidParameter(f"{key}: expected well-formed XML in {str(path)!r}, got {exc}") from None
    if root.tag == "robot":
        return "urdf"
    if root.tag == "mujoco":
        return "mjcf"
    raise InvalidParameter(f"{key}: expected a URDF (<robot>) or MJCF (<mujoco>) file, got <{root.tag}> "
                           f"in {str(path)!r}")


def robot_source(model: str | Path = "ra605", *, lock: tuple[str, ...] = (), key: str = "robot.model",
                 balance_inertia: bool = False) -> RobotSource:
    """Resolve ``model`` (a builtin name or a file path) into the text both engines read.

    Parameters
    ----------
    model : str or Path
        ``ra605`` (default), ``ur5``, ``ur10``, ``panda`` or a path to a URDF
        or MJCF file of a serial manipulator with revolute joints.
    lock : tuple of str, keyword-only
        Further joints the loader locks, e.g. gripper fingers (recorded in ``locked_joints``).
    key : str, keyword-only
        Name of the setting, for error messages.
    balance_inertia : bool, keyword-only
        Replace link inertias MuJoCo refuses (URDF only; module docstring) instead of refusing the file.

    Examples
    --------
    >>> robot_source("ur5").format, robot_source("ra605").format
    ('urdf', 'mjcf')
    """
    name = str(model)
    if name in BUILTIN_ROBOTS:
        rel, builtin_lock = BUILTIN_ROBOTS[name]
        if name == "ra605":
            path = Path(str(resources.files("ctilc_runtime.sim.robot").joinpath(rel)))
        else:
            path = example_robot_data_dir() / rel
        lock = tuple(builtin_lock) + tuple(lock)
    else:
        if not name.strip():
            raise InvalidParameter(f"{key}: expected one of {sorted(BUILTIN_ROBOTS)} or a file path, got ''")
        path = Path(name).expanduser()
    text = _read(path, key)
    fmt = _format_of(text, path, key)
    efforts: dict[str, float] = {}
    where = key if name in BUILTIN_ROBOTS else f"{key}: {path.name}"
    if fmt == "urdf":
        text = prepare_urdf(text, key=where, balance_inertia=balance_inertia)
        efforts = _effort_limits(text)
    elif balance_inertia:
        raise InvalidParameter(f"robot.balance_inertia: supported for URDF files (both engines read the balanced "
                               f"text), got the MJCF file {path.name}; fix its <inertial> elements instead")
    return RobotSource(name, path, fmt, text, tuple(lock), efforts)


def _effort_limits(urdf_text: str) -> dict[str, float]:
    """``<limit effort>`` of every non-fixed joint (positive values only)."""
    out = {}
    for joint in ET.fromstring(urdf_text).findall("joint"):
        limit = joint.find("limit")
        if joint.get("type") != "fixed" and limit is not None:
            try:
                effort = float(limit.get("effort", "0"))
            except ValueError:
                continue
            if np.isfinite(effort) and effort > 0.0:
                out[joint.get("name")] = effort
    return out


def _refused_link(text: str) -> tuple[str, str] | None:
    """(link, MuJoCo's reason) when MuJoCo refuses a link's inertia in ``text`` (its own check), else None."""
    try:
        mujoco.MjSpec.from_string(text).compile()
    except ValueError as exc:
        message = " ".join(str(exc).split())
        found = re.search(r"error '([^']*inerti[^']*)'.*Element name '([^']+)'", message)
        if found:
            return found.group(2), found.group(1)
    return None


def _balance_link(root: ET.Element, name: str) -> bool:
    """Replace ``name``'s inertia by the isotropic one of the same trace, at least a solid sphere's of
    radius :data:`BALANCE_MIN_RADIUS_M` of its mass (MuJoCo's ``balanceinertia`` rule, written where both
    engines read it); False when the link has no inertia element."""
    link = next((lk for lk in root.findall("link") if lk.get("name") == name), None)
    inertia = None if link is None else link.find("inertial/inertia")
    mass = None if link is None else link.find("inertial/mass")
    if inertia is None:
        return False
    m = max(float(mass.get("value", "0")) if mass is not None else 0.0, 0.0)
    trace = sum(float(inertia.get(k, "0")) for k in ("ixx", "iyy", "izz"))
    iso = max(trace / 3.0, 0.4 * m * BALANCE_MIN_RADIUS_M ** 2, 1e-12)
    for k in ("ixx", "iyy", "izz"):
        inertia.set(k, repr(iso))
    for k in ("ixy", "ixz", "iyz"):
        inertia.set(k, "0")
    return True


def _checked_inertials(text: str, *, balance: bool, key: str) -> str:
    """``text`` once MuJoCo accepts every link inertia: refused naming the link, or balanced link by link."""
    root = ET.fromstring(text)
    balanced: list[str] = []
    for _ in range(len(root.findall("link")) + 1):
        refused = _refused_link(text)
        if refused is None:
            return text
        link, why = refused
        if not balance:
            raise InvalidParameter(f"{key}: MuJoCo refuses the inertia of link {link!r} ({why}); set "
                                   f"robot.balance_inertia = true to replace it by the isotropic inertia of the "
                                   f"same trace in both engines, or fix the file")
        if link in balanced or not _balance_link(root, link):
            raise InvalidParameter(f"{key}: MuJoCo refuses the inertia of link {link!r} ({why}) even balanced")
        balanced.append(link)
        text = ET.tostring(root, encoding="unicode")
    return text


def prepare_urdf(text: str, *, lock: tuple[str, ...] = (), key: str = "robot.model",
                 balance_inertia: bool = False) -> str:
    """URDF text without geometry, with ``lock`` joints fixed and continuous joints revolute.

    The loader locks joints in both engines itself (``lock`` empty); a ``<mimic>`` is kept (MuJoCo imports it
    as a joint coupling the loader removes with the joints it locks, or refuses).  ``balance_inertia``: see
    the module docstring.
    """
    root = ET.fromstring(text)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    unnamed = [i for i, j in enumerate(root.findall("joint")) if not (j.get("name") or "").strip()]
    if unnamed:
        raise InvalidParameter(f"{key}: expected a name on every <joint>, got <joint> number {unnamed[0] + 1} "
                               f"without one")
    joints = {j.get("name"): j for j in root.findall("joint")}
    missing = [name for name in lock if name not in joints]
    if missing:
        raise InvalidParameter(f"{key}: joints to lock {missing} are not in the file (joints: {sorted(joints)})")
    for name, joint in joints.items():
        if name in lock:
            joint.set("type", "fixed")
            for tag in ("limit", "dynamics", "mimic", "safety_controller"):
                for element in joint.findall(tag):
                    joint.remove(element)
        elif joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
            limit.set("lower", repr(-2 * np.pi))
            limit.set("upper", repr(2 * np.pi))
    for element in list(root):
        if element.tag not in ("link", "joint"):
            root.remove(element)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", discardvisual="true", fusestatic="false", balanceinertia="false",
                  angle="radian", inertiafromgeom="false")
    return _checked_inertials(ET.tostring(root, encoding="unicode"), balance=balance_inertia, key=key)


def check_independent_joints(mj_model: mujoco.MjModel, *, where: str) -> None:
    """Raise unless the joints move independently under the torques ctilc applies.

    Refused: any ``<equality>`` constraint (joint or tendon couplings, welds, connects: the analysis and the
    computed torque know none of them) and any actuator that is not a plain torque motor on a joint
    (``<position>``/``<velocity>`` servos or actuator dynamics add a feedback loop the model does not have).
    """
    m = mj_model
    for i in range(m.neq):
        kind = mujoco.mjtEq(int(m.eq_type[i])).name.removeprefix("mjEQ_").lower()
        name = m.eq(i).name or f"number {i + 1}"
        raise InvalidParameter(f"{where}: expected independent joints (ctilc does not model couplings), got the "
                               f"<equality> constraint <{kind}> {name!r}"
                               f"{'; lock its joints (robot.lock_joints) to remove it' if kind == 'joint' else ''}")
    for i in range(m.nu):
        plain = (m.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_dyntype[i] == 0
                 and m.actuator_biastype[i] == 0 and m.actuator_gaintype[i] == 0 and m.actuator_gainprm[i, 0] == 1.0)
        if not plain:
            name = m.actuator(i).name or f"number {i + 1}"
            raise InvalidParameter(f"{where}: expected <motor> actuators on joints (ctrl = torque / gear), got "
                                   f"actuator {name!r} with a transmission, gain, bias or dynamics of its own")


def check_serial_chain(mj_model: mujoco.MjModel, *, where: str) -> None:
    """Raise unless every joint is a hinge and each joint's body descends from the previous one's."""
    m = mj_model
    if m.njnt == 0:
        raise InvalidParameter(f"{where}: expected at least one revolute joint, got none")
    names = [m.joint(i).name for i in range(m.njnt)]
    for i in range(m.njnt):
        if m.jnt_type[i] != mujoco.mjtJoint.mjJNT_HINGE:
            kind = mujoco.mjtJoint(int(m.jnt_type[i])).name.removeprefix("mjJNT_").lower()
            raise InvalidParameter(f"{where}: expected revolute joints only, got {kind} joint {names[i]!r}; lock it "
                                   f"(robot.lock_joints) or start the chain below it (robot.base_link)")
    bodies = [int(m.jnt_bodyid[i]) for i in range(m.njnt)]
    if len(set(bodies)) != len(bodies):
        raise InvalidParameter(f"{where}: expected one joint per body (a serial chain), got several on one body")
    for prev, body, name in zip(bodies, bodies[1:], names[1:]):
        b = body
        while b > 0 and b != prev:
            b = int(m.body_parentid[b])
        if b != prev:
            raise InvalidParameter(f"{where}: expected a serial chain, but joint {name!r} does not follow "
                                   f"the previous joint (branching or non-serial model)")
