"""One serial chain out of a model file: locked joints, a base and a tip link.

A model file often holds more than the arm: gripper fingers (prismatic, or
revolute with ``<mimic>`` couplings), a second arm, a head, a mobile base.
ctilc controls one serial chain of revolute joints, so everything else is
*locked*: the joint is removed and its child body stays rigidly attached to
its parent at the file's reference configuration (q = 0), its mass and
inertia kept.  Both engines lock the same joints with their own tools:
MuJoCo by deleting the joints (and the actuators and joint couplings on
them) from the :class:`mujoco.MjSpec` before compiling, Pinocchio by
:func:`pinocchio.buildReducedModel` at its neutral configuration (q = 0 for
revolute and prismatic joints).  :func:`~ctilc_runtime.sim.robot.model.check_engine_agreement`
then checks that they still describe one plant.

What is locked (:func:`select_chain`):

* ``lock`` = a list of joint names: those joints;
* ``lock = "auto"``: joints whose name contains one of :data:`AUTO_NAME_PARTS`
  (fingers, grippers, jaws, claws, hands) below a joint whose name does not
  (the arm's), prismatic joints with no revolute
  joint below them (distal prismatic joints: linear grippers, tool slides),
  and the ``<mimic>`` followers of a locked joint;
* ``lock = "none"``: nothing;
* with ``tip_link`` (and optionally ``base_link``, default the root), also
  every joint that is not on the path from ``base_link`` to ``tip_link``:
  the other arm of a dual-arm robot, the head, the torso lift, the wheels.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["AUTO_NAME_PARTS", "ChainSelection", "select_chain", "lock_in_spec", "reduce_pinocchio", "pinocchio_urdf",
           "LOCKED_SUFFIX"]

#: Name parts (case-insensitive) of the joints ``lock = "auto"`` locks: the end effector's, not the arm's.
AUTO_NAME_PARTS = ("finger", "gripper", "jaw", "claw", "thumb", "hand")


@dataclass(frozen=True)
class ChainSelection:
    """The joints locked to leave one serial chain, and why.

    Attributes
    ----------
    locked : tuple of str
        Joint names locked (in the file's order).
    reasons : dict
        Joint name -> why it was locked (``"listed in robot.lock_joints"``, ``"auto: name contains 'finger'"``, ...).
    base_link, tip_link : str
        The chain's ends ("" when not given: the root, and the leaf of the only chain).
    locked_bodies : tuple of str
        The bodies the locked joints moved (the tool end is looked for above them).
    """

    locked: tuple[str, ...] = ()
    reasons: dict[str, str] = field(default_factory=dict)
    base_link: str = ""
    tip_link: str = ""
    locked_bodies: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, object]:
        """JSON-ready dict (``ctilc design --json`` ``robot_import``)."""
        return {"locked_joints": list(self.locked), "reasons": dict(self.reasons),
                "base_link": self.base_link, "tip_link": self.tip_link}


def _joint_names(m: mujoco.MjModel) -> list[str]:
    return [m.joint(j).name for j in range(m.njnt)]


def _is_below(m: mujoco.MjModel, body: int, ancestor: int) -> bool:
    """``body`` is ``ancestor`` or one of its descendants."""
    while body > 0 and body != ancestor:
        body = int(m.body_parentid[body])
    return body == ancestor


def _joint_couplings(m: mujoco.MjModel) -> list[tuple[int, int, str]]:
    """(follower joint, leader joint, name) of every joint equality (URDF ``<mimic>`` imports as one)."""
    out = []
    for i in range(m.neq):
        if m.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT:
            out.append((int(m.eq_obj1id[i]), int(m.eq_obj2id[i]), m.eq(i).name or f"number {i + 1}"))
    return out


def _auto(m: mujoco.MjModel) -> dict[str, str]:
    names = _joint_names(m)
    reasons: dict[str, str] = {}
    parts = [next((p for p in AUTO_NAME_PARTS if p in n.lower()), None) for n in names]
    for j, name in enumerate(names):
        part = parts[j]
        # an end-effector joint sits below an arm joint (finger_edu's joints are all "finger" joints: its arm)
        below_arm = any(parts[k] is None and k != j and _is_below(m, int(m.jnt_bodyid[j]), int(m.jnt_bodyid[k]))
                        for k in range(m.njnt))
        if part is not None and below_arm:
            reasons[name] = f"auto: name contains {part!r}, below the arm's joints (end effector)"
        elif m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE and not any(
                m.jnt_type[k] == mujoco.mjtJoint.mjJNT_HINGE and _is_below(m, int(m.jnt_bodyid[k]),
                                                                            int(m.jnt_bodyid[j]))
                for k in range(m.njnt)):
            reasons[name] = "auto: distal prismatic joint (no revolute joint below it)"
    grew = True
    while grew:                                   # mimic followers of locked joints, to a fixed point
        grew = False
        for follower, leader, _ in _joint_couplings(m):
            if names[leader] in reasons and names[follower] not in reasons and leader >= 0:
                reasons[names[follower]] = f"auto: <mimic> follower of the locked joint {names[leader]!r}"
                grew = True
    return reasons


def _body_id(m: mujoco.MjModel, name: str, key: str, where: str) -> int:
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    if b < 0:
        known = [m.body(i).name for i in range(1, m.nbody)]
        raise InvalidParameter(f"{key}: expected a link of {where}, got {name!r} (links: "
                               f"{', '.join(known[:12])}{', ...' if len(known) > 12 else ''})")
    return b


def _off_path(m: mujoco.MjModel, base_link: str, tip_link: str, where: str) -> dict[str, str]:
    """Joints not on the path from ``base_link`` (default: the world) down to ``tip_link``."""
    tip = _body_id(m, tip_link, "robot.tip_link", where)
    base = _body_id(m, base_link, "robot.base_link", where) if base_link else 0
    if not _is_below(m, tip, base):
        raise InvalidParameter(f"robot.base_link: expected an ancestor of robot.tip_link {tip_link!r} in {where}, "
                               f"got {base_link!r}")
    path = set()
    b = tip
    while b != base:
        path.add(b)
        b = int(m.body_parentid[b])
    ends = f"{base_link or 'the root'} to {tip_link}"
    return {m.joint(j).name: f"not on the chain from {ends}" for j in range(m.njnt)
            if int(m.jnt_bodyid[j]) not in path}


def _depth(m: mujoco.MjModel, body: int) -> int:
    d = 0
    while body > 0:
        body, d = int(m.body_parentid[body]), d + 1
    return d


def _branch_tips(m: mujoco.MjModel, moving: list[int]) -> list[str]:
    """The deepest body below each moving joint that has no moving joint below it (a branch's end)."""
    tips = []
    for j in moving:
        bj = int(m.jnt_bodyid[j])
        if any(k != j and _is_below(m, int(m.jnt_bodyid[k]), bj) for k in moving):
            continue
        below = [b for b in range(1, m.nbody) if _is_below(m, b, bj)]
        tips.append(m.body(max(below, key=lambda b: (_depth(m, b), -b))).name)
    return tips


def select_chain(m: mujoco.MjModel, *, lock: str | tuple[str, ...] = (), base_link: str = "", tip_link: str = "",
                 builtin: tuple[str, ...] = (), where: str = "robot.model") -> ChainSelection:
    """Decide which joints of the full model ``m`` to lock (module docstring).

    Parameters
    ----------
    m : mujoco.MjModel
        The file compiled as it is (every joint present).
    lock : str or tuple of str, keyword-only
        ``"auto"``, ``"none"`` or joint names (``robot.lock_joints``).
    base_link, tip_link : str, keyword-only
        The chain's ends (``robot.base_link``, ``robot.tip_link``); "" for none.
    builtin : tuple of str, keyword-only
        Joints a builtin arm always locks (Panda's fingers).
    where : str, keyword-only
        Prefix of error messages (the key and the file).

    Raises
    ------
    InvalidParameter
        An unknown joint or link, a base that is not above the tip, or a tree left with several branches
        of moving joints (the message lists their tips and names ``robot.tip_link``).
    """
    names = _joint_names(m)
    reasons = {n: "locked by the builtin arm (not an arm joint)" for n in builtin}
    if lock == "auto":
        reasons.update({k: v for k, v in _auto(m).items() if k not in reasons})
    elif lock != "none":
        missing = [n for n in lock if n not in names]
        if missing:
            raise InvalidParameter(f"robot.lock_joints: expected joints of {where}, got {missing} (joints: "
                                   f"{', '.join(n or '<unnamed>' for n in names)})")
        reasons.update({n: "listed in robot.lock_joints" for n in lock if n not in reasons})
    if tip_link:
        reasons.update({k: v for k, v in _off_path(m, base_link, tip_link, where).items() if k not in reasons})
    elif base_link:
        raise InvalidParameter(f"robot.base_link: expected robot.tip_link with it (the chain's other end), "
                               f"got base_link = {base_link!r} alone")
    unnamed = [j + 1 for j, n in enumerate(names) if not n and n in reasons]
    if unnamed:
        raise InvalidParameter(f"{where}: expected a name on joint number {unnamed[0]} to lock it")
    moving = [j for j, n in enumerate(names) if n not in reasons]
    tips = _branch_tips(m, moving)
    if len(tips) > 1:
        raise InvalidParameter(f"{where}: expected a serial chain, got a tree whose moving joints end in "
                               f"{len(tips)} branches (tips {', '.join(repr(t) for t in tips)}); set robot.tip_link "
                               f"(and robot.base_link) to take one chain, or lock the others with robot.lock_joints")
    locked = tuple(n for n in names if n in reasons)
    bodies = tuple(m.body(int(m.jnt_bodyid[j])).name for j, n in enumerate(names) if n in reasons)
    return ChainSelection(locked, {n: reasons[n] for n in locked}, base_link, tip_link, bodies)


def lock_in_spec(spec: mujoco.MjSpec, m: mujoco.MjModel, selection: ChainSelection, *, urdf: bool,
                 where: str) -> None:
    """Delete the locked joints from ``spec`` (the file ``m`` was compiled from), with their actuators and the
    joint couplings they end; a coupling from a locked joint to a free one is refused."""
    locked = set(selection.locked)
    names = _joint_names(m)
    for follower, leader, eq_name in _joint_couplings(m):
        if names[follower] in locked:
            continue                                    # the follower is fixed: the coupling is gone with it
        if urdf and (leader < 0 or names[leader] not in locked):
            # A coupling q_j = m q_i + c: neither the controller nor the analysis models it (issue 27: the run then
            # blamed the ILC for it).
            raise InvalidParameter(f"{where}: expected independent joints (ctilc does not model couplings), got "
                                   f"<mimic joint={names[leader] if leader >= 0 else '?'!r}> in <joint "
                                   f"name={names[follower]!r}>; lock {names[follower]!r} (robot.lock_joints) to "
                                   f"keep its link rigid")
        if leader >= 0 and names[leader] in locked:
            what = (f"<mimic joint={names[leader]!r}> in <joint name={names[follower]!r}>" if urdf else
                    f"the <equality> constraint <joint> {eq_name!r}")
            raise InvalidParameter(f"{where}: expected independent joints (ctilc does not model couplings), got "
                                   f"{what} whose leader is locked; lock {names[follower]!r} too (robot.lock_joints)")
    for eq in list(spec.equalities):
        if eq.type == mujoco.mjtEq.mjEQ_JOINT and (eq.name1 in locked or eq.name2 in locked):
            spec.delete(eq)
    for act in list(spec.actuators):
        if act.trntype == mujoco.mjtTrn.mjTRN_JOINT and act.target in locked:
            spec.delete(act)
    for name in selection.locked:
        spec.delete(spec.joint(name))


#: Suffix given (in Pinocchio's copy of a URDF only) to a locked joint that shares its name with a link.
LOCKED_SUFFIX = "__ctilc_locked"


def pinocchio_urdf(text: str, selection: ChainSelection) -> str:
    """The URDF text for Pinocchio: a locked joint named like a link (so100's ``gripper``) renamed, since
    ``buildReducedModel`` cannot tell the joint's frame from the link's; the joint disappears with the lock."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    links = {link.get("name") for link in root.findall("link")}
    clash = {n for n in selection.locked if n in links}
    if not clash:
        return text
    for joint in root.findall("joint"):
        if joint.get("name") in clash:
            joint.set("name", joint.get("name") + LOCKED_SUFFIX)
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") in clash:
            mimic.set("joint", mimic.get("joint") + LOCKED_SUFFIX)
    return ET.tostring(root, encoding="unicode")


def reduce_pinocchio(model: pin.Model, selection: ChainSelection, *, where: str) -> pin.Model:
    """``pinocchio.buildReducedModel`` of ``model`` with the locked joints fixed at the neutral configuration."""
    if not selection.locked:
        return model
    ids = []
    for name in selection.locked:
        name = name if model.existJointName(name) else name + LOCKED_SUFFIX
        if not model.existJointName(name):
            raise InvalidParameter(f"{where}: Pinocchio has no joint {name!r} to lock (joints: "
                                   f"{list(model.names[1:])})")
        ids.append(int(model.getJointId(name)))
    try:
        return pin.buildReducedModel(model, ids, np.asarray(pin.neutral(model)))
    except ValueError as exc:                   # e.g. a joint named like a link in an MJCF file
        raise InvalidParameter(f"{where}: Pinocchio cannot lock {list(selection.locked)}: {exc}") from None
