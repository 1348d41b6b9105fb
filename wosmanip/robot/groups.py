"""MoveIt planning groups: the joints an SRDF group plans, as MoveIt reads them.

An SRDF ``<group>`` lists any mix of

- ``<joint name=J/>``: the joint J;
- ``<link name=L/>``: the joint whose child link is L (L's parent joint);
- ``<chain base_link=B tip_link=T/>``: every joint on the URDF tree path from B to T (T's parent
  joint, its parent link's parent joint, ... up to B; when B is not an ancestor of T, the joints
  from both up to their common ancestor, as MoveIt does);
- ``<group name=G/>``: the joints of the subgroup G (recursively; a cycle is an error).

The group's *planning* joints are those with a configuration variable in the model: fixed
joints, the SRDF's virtual joint (MoveIt's root joint, held at the identity), the SRDF's
``<passive_joint>``s and URDF ``<mimic>`` joints are left out, as MoveIt leaves them out of a
group's active variables. The order is the model's (MoveIt sorts a group's joints by their index
in the model too).

``srdf_groups`` reads the groups of a file; ``group_joints`` resolves one against a URDF, and
refuses with one line a group the SRDF lacks or one that names a joint or link the URDF lacks
(an SRDF written for another robot).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InvalidInputError

__all__ = ["SrdfGroup", "UrdfTree", "group_joints", "srdf_groups", "srdf_info", "urdf_tree"]


@dataclass(frozen=True)
class SrdfGroup:
    """One ``<group>`` of an SRDF, as written.

    Attributes:
        name: the group's name.
        joints: ``<joint>`` names; links: ``<link>`` names; chains: (base_link, tip_link);
        subgroups: ``<group>`` names, in file order.
    """

    name: str
    joints: tuple[str, ...] = ()
    links: tuple[str, ...] = ()
    chains: tuple[tuple[str, str], ...] = ()
    subgroups: tuple[str, ...] = ()


@dataclass(frozen=True)
class SrdfInfo:
    """What an SRDF says about planning: its groups, virtual and passive joints."""

    groups: Mapping[str, SrdfGroup] = field(default_factory=dict)
    virtual_joints: tuple[str, ...] = ()
    passive_joints: tuple[str, ...] = ()


@dataclass(frozen=True)
class UrdfTree:
    """The joint tree of a URDF: per joint its type, parent and child link, and the mimic
    joints."""

    joint_type: Mapping[str, str]
    parent: Mapping[str, str]  # joint -> parent link
    child: Mapping[str, str]  # joint -> child link
    mimic: frozenset[str]
    links: frozenset[str]

    def parent_joint(self, link: str) -> str | None:
        """The joint whose child is ``link`` (None for the root link)."""
        return self._child_to_joint.get(link)

    @property
    def _child_to_joint(self) -> dict[str, str]:
        return {c: j for j, c in self.child.items()}

    def path_to_root(self, link: str) -> list[tuple[str, str]]:
        """[(link, its parent joint), ...] from ``link`` up to the root (the root link last,
        with no joint: it is not listed)."""
        up = self._child_to_joint
        out, seen = [], set()
        while link in up and link not in seen:
            seen.add(link)
            joint = up[link]
            out.append((link, joint))
            link = self.parent[joint]
        out.append((link, ""))
        return out


def _read_xml(path: Path, what: str) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InvalidInputError(
            f"cannot read {what} {str(path)!r}: {exc}", name=what.lower(), value=str(path)
        ) from exc


def urdf_tree(urdf: str | Path) -> UrdfTree:
    """The joint tree of a URDF file."""
    root = _read_xml(Path(urdf), "URDF")
    jtype, parent, child, mimic = {}, {}, {}, set()
    for j in root.iter("joint"):
        name = j.get("name")
        p, c = j.find("parent"), j.find("child")
        if name is None or p is None or c is None:
            continue
        jtype[name] = j.get("type", "")
        parent[name], child[name] = p.get("link", ""), c.get("link", "")
        if j.find("mimic") is not None:
            mimic.add(name)
    links = frozenset(link.get("name", "") for link in root.iter("link"))
    return UrdfTree(jtype, parent, child, frozenset(mimic), links)


def srdf_info(srdf: str | Path) -> SrdfInfo:
    """The groups, virtual joints and passive joints of an SRDF file."""
    root = _read_xml(Path(srdf), "SRDF")
    groups: dict[str, SrdfGroup] = {}
    for g in root.findall("group"):
        name = g.get("name")
        if not name:
            continue
        chains = tuple((c.get("base_link", ""), c.get("tip_link", "")) for c in g.findall("chain"))
        groups[name] = SrdfGroup(
            name=name,
            joints=tuple(e.get("name", "") for e in g.findall("joint")),
            links=tuple(e.get("name", "") for e in g.findall("link")),
            chains=chains,
            subgroups=tuple(e.get("name", "") for e in g.findall("group")),
        )
    virtual = tuple(v.get("name", "") for v in root.findall("virtual_joint"))
    passive = tuple(p.get("name", "") for p in root.iter("passive_joint"))
    return SrdfInfo(groups=groups, virtual_joints=virtual, passive_joints=passive)


def srdf_groups(srdf: str | Path) -> dict[str, SrdfGroup]:
    """The planning groups of an SRDF file, by name, in file order."""
    return dict(srdf_info(srdf).groups)


def _chain(tree: UrdfTree, base: str, tip: str, where: str) -> list[str]:
    for link in (base, tip):
        if link not in tree.links:
            raise InvalidInputError(
                f"{where}: chain link {link!r} is not a link of the URDF",
                name="group",
                value=link,
            )
    up_tip = tree.path_to_root(tip)
    tip_links = [link for link, _ in up_tip]
    if base in tip_links:  # base is an ancestor of tip (or tip itself)
        return [j for link, j in up_tip[: tip_links.index(base)]]
    up_base = tree.path_to_root(base)
    base_links = [link for link, _ in up_base]
    common = next((link for link in tip_links if link in base_links), None)
    if common is None:
        raise InvalidInputError(
            f"{where}: chain from {base!r} to {tip!r}: the links are not in one tree",
            name="group",
            value=(base, tip),
        )
    return [j for link, j in up_tip[: tip_links.index(common)]] + [
        j for link, j in up_base[: base_links.index(common)]
    ]


def _group_members(
    info: SrdfInfo, tree: UrdfTree, name: str, where: str, stack: tuple[str, ...] = ()
) -> list[str]:
    if name in stack:
        raise InvalidInputError(
            f"{where}: group {name!r} contains itself ({' -> '.join((*stack, name))})",
            name="group",
            value=name,
        )
    group = info.groups.get(name)
    if group is None:
        known = sorted(info.groups)
        raise InvalidInputError(
            f"{where}: no planning group {name!r}; its groups are {known}"
            if stack == ()
            else f"{where}: group {stack[-1]!r} names subgroup {name!r}, which it does not "
            f"define; its groups are {known}",
            name="group",
            value=name,
        )
    at = f"{where}: group {name!r}"
    joints: list[str] = []
    for j in group.joints:
        if j not in tree.joint_type and j not in info.virtual_joints:
            raise InvalidInputError(
                f"{at} names joint {j!r}, which the URDF does not have (an SRDF for another "
                "robot?)",
                name="group",
                value=j,
            )
        joints.append(j)
    for link in group.links:
        if link not in tree.links:
            raise InvalidInputError(
                f"{at} names link {link!r}, which the URDF does not have (an SRDF for another "
                "robot?)",
                name="group",
                value=link,
            )
        parent = tree.parent_joint(link)
        if parent is not None:
            joints.append(parent)
    for base, tip in group.chains:
        joints += _chain(tree, base, tip, at)
    for sub in group.subgroups:
        joints += _group_members(info, tree, sub, where, (*stack, name))
    return list(dict.fromkeys(joints))


def group_joints(
    urdf: str | Path | UrdfTree, srdf: str | Path, group: str, model_joints: list[str] | None = None
) -> tuple[str, ...]:
    """The planning joints of an SRDF group (module docstring).

    Args:
        urdf: the URDF file (or its ``urdf_tree``).
        srdf: the SRDF file.
        group: the group's name.
        model_joints: the joint names of the model in model order (Pinocchio's
            ``model.names[1:]``), for the order of the result; None: URDF file order.

    Returns:
        The group's movable, non-passive, non-mimic joints, in model order.

    Raises:
        InvalidInputError: no such group (the message lists the groups), a joint or link the
            URDF lacks, a chain across two trees, a group that contains itself, or a group with
            no movable joint.
    """
    tree = urdf if isinstance(urdf, UrdfTree) else urdf_tree(urdf)
    info = srdf_info(srdf)
    where = f"SRDF {str(srdf)!r}"
    members = set(_group_members(info, tree, group, where))
    held = set(info.passive_joints) | set(tree.mimic) | set(info.virtual_joints)
    movable = [
        j
        for j in (model_joints if model_joints is not None else list(tree.joint_type))
        if j in members and j not in held and tree.joint_type.get(j, "fixed") != "fixed"
    ]
    if not movable:
        raise InvalidInputError(
            f"{where}: group {group!r} has no movable joint (its joints {sorted(members)} are "
            "fixed, passive or mimic)",
            name="group",
            value=group,
        )
    return tuple(movable)
