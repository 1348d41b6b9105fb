"""The self-collision model of a URDF without an SRDF: generated as MoveIt's setup assistant does.

A URDF alone has no collision pairs, so a robot loaded from one used to check no self collision
at all while its plans still read "certified". ``generated_srdf`` writes the SRDF that makes the
check sound: every pair of geometries on two links is checked except

- **Adjacent**: a URDF parent link and its child (joined by a joint, fixed or moving): they
  touch at their joint by design;
- **Default**: pairs in collision at the reference configuration (the neutral configuration held
  in the joint limits, the one ``load_robot`` plans from by default): a model that overlaps
  there, say a link mesh running into its neighbour's, would otherwise leave no configuration
  free;
- **Always**: pairs in collision at every one of ``SAMPLES`` seeded random configurations:
  overlapping whatever the joints do, they carry no information.

Links that a chain of fixed joints puts on one Pinocchio joint move rigidly together, and
Pinocchio never pairs their geometries (``addAllCollisionPairs``), so they need no entry.

The file (``<robot><disable_collisions link1= link2= reason=/></robot>``) goes to the user cache
folder (``wosmanip.robot.cover_cache.cache_dir()``, under ``srdf/``), keyed by a SHA-256 of the
URDF text, the collision geometry and ``SRDF_FORMAT``; it is read back like any SRDF, and can be
passed back as ``load_robot(..., srdf=path)`` (``wosmanip plan --srdf``). A cached file is
spot-checked before it is used (``_spot_check``): a disabled pair it adds leaves the
certificate, so one that is not adjacent, or does not collide where its reason says, means the
file is rebuilt.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from ..errors import WosmanipError

__all__ = ["SAMPLES", "SRDF_FORMAT", "DisabledPair", "disabled_pairs", "generated_srdf"]

log = logging.getLogger(__name__)

#: Bumped whenever the generator changes what it writes: old cache entries then miss.
SRDF_FORMAT = "wosmanip-srdf-v1"

#: Random configurations a pair must collide at (every one) to be disabled as "Always".
SAMPLES = 1000


@dataclass(frozen=True)
class DisabledPair:
    """A link pair left out of the self-collision check.

    Attributes:
        link1, link2: link names (frames carrying collision geometry), in model order.
        reason: "Adjacent", "Default" or "Always" (module docstring), as MoveIt writes them.
    """

    link1: str
    link2: str
    reason: str


def _links(model: pin.Model, collision: pin.GeometryModel) -> list[tuple[str, int, str]]:
    """(link name, Pinocchio joint, URDF parent link or "") of each link carrying collision
    geometry, in model order."""
    frames = model.frames
    out: dict[str, tuple[int, str]] = {}
    for g in collision.geometryObjects:
        f = frames[g.parentFrame]
        # A link's body frame hangs from its joint's frame, which hangs from the parent link's.
        joint = frames[f.parentFrame]
        parent = frames[joint.parentFrame] if joint.type != pin.FrameType.BODY else joint
        name = parent.name if parent.type == pin.FrameType.BODY and parent.name != f.name else ""
        out.setdefault(f.name, (int(g.parentJoint), name))
    return [(k, j, p) for k, (j, p) in out.items()]


def _random_configurations(model: pin.Model, q_ref: np.ndarray, m: int, seed: int) -> np.ndarray:
    """(m, nq) configurations: every 1-DoF joint with finite limits uniform in them, the others
    (continuous, free-flyer) at their reference value."""
    rng = np.random.default_rng(seed)
    qs = np.tile(q_ref, (m, 1))
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for jid in range(1, model.njoints):
        i = model.idx_qs[jid]
        if model.nqs[jid] == 1 and np.isfinite(lo[i]) and np.isfinite(hi[i]):
            qs[:, i] = rng.uniform(lo[i], hi[i], size=m)
    return qs


def disabled_pairs(
    model: pin.Model,
    collision: pin.GeometryModel,
    q_ref: np.ndarray,
    *,
    samples: int = SAMPLES,
    seed: int = 0,
) -> list[DisabledPair]:
    """The link pairs to leave out of the self-collision check (module docstring).

    Args:
        model: the kinematic model.
        collision: its collision geometry (its own pairs are not used or changed).
        q_ref: (nq,) the reference configuration, within the joint limits.
        samples: random configurations for the "Always" test.
        seed: seed of those configurations.

    Returns:
        Every link pair whose geometries are not all checked, with its reason, in model order.
    """
    links = _links(model, collision)
    link_of = [model.frames[g.parentFrame].name for g in collision.geometryObjects]
    out: list[DisabledPair] = []
    candidates: dict[tuple[str, str], list[tuple[int, int]]] = {}
    for a, (la, ja, pa) in enumerate(links):
        for lb, jb, pb in links[a + 1 :]:
            if pa == lb or pb == la:
                out.append(DisabledPair(la, lb, "Adjacent"))
            elif ja != jb:  # one joint: rigid, never paired
                candidates[(la, lb)] = []
    n = len(link_of)
    for i in range(n):
        for j in range(i + 1, n):
            key = (link_of[i], link_of[j])
            key = key if key in candidates else key[::-1]
            if key in candidates:
                candidates[key].append((i, j))
    if not candidates:
        return out
    # One geometry model holding exactly the candidate pairs, checked in C++ per configuration.
    probe = collision.copy()
    probe.removeAllCollisionPairs()
    index: dict[tuple[str, str], list[int]] = {}
    for key, pairs in candidates.items():
        for i, j in pairs:
            probe.addCollisionPair(pin.CollisionPair(i, j))
            index.setdefault(key, []).append(len(probe.collisionPairs) - 1)
    data, gdata = model.createData(), pin.GeometryData(probe)

    def colliding(q: np.ndarray) -> set[tuple[str, str]]:
        pin.computeCollisions(model, data, probe, gdata, q, False)
        res = gdata.collisionResults
        return {k for k, ids in index.items() if any(res[p].isCollision() for p in ids)}

    default = colliding(np.asarray(q_ref, dtype=float))
    always = set(candidates) - default
    for q in _random_configurations(model, np.asarray(q_ref, dtype=float), samples, seed):
        if not always:
            break
        always &= colliding(q)
    for key in candidates:
        if key in default:
            out.append(DisabledPair(*key, "Default"))
        elif key in always:
            out.append(DisabledPair(*key, "Always"))
    return out


def srdf_text(name: str, pairs: list[DisabledPair], note: str = "") -> str:
    """An SRDF holding the disabled pairs (what ``pinocchio.removeCollisionPairs`` reads)."""
    lines = ['<?xml version="1.0"?>']
    if note:
        lines.append(f"<!-- {note} -->")
    lines.append(f"<robot name={quoteattr(name)}>")
    for p in pairs:
        lines.append(
            f"  <disable_collisions link1={quoteattr(p.link1)} link2={quoteattr(p.link2)} "
            f"reason={quoteattr(p.reason)}/>"
        )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def _key(urdf: Path, collision: pin.GeometryModel) -> str:
    from .cover_cache import geometry_bytes

    h = hashlib.sha256(f"{SRDF_FORMAT}|{SAMPLES}".encode())
    h.update(Path(urdf).read_bytes())
    for g in collision.geometryObjects:  # meshes live outside the URDF
        part = geometry_bytes(g)
        h.update(len(part).to_bytes(8, "little") + part)
    return h.hexdigest()


#: Configurations at which a cached file's "Always" pairs must collide (the generator's first
#: ones, so a file it wrote always passes).
SPOT_CHECKS = 8


def _spot_check(path: Path, model: pin.Model, collision: pin.GeometryModel,
                q_ref: np.ndarray) -> str | None:  # fmt: skip
    """Why the cached SRDF at ``path`` cannot be the generator's, or None.

    A disabled pair leaves the certificate, so a cached file is checked before it is used:
    every entry must name two links with collision geometry and a known reason, "Adjacent"
    pairs must be a URDF parent and child, "Default" pairs must collide at the reference
    configuration, and "Always" pairs at each of the generator's first ``SPOT_CHECKS`` random
    configurations. About a millisecond per configuration on a 7-joint arm.
    """
    import xml.etree.ElementTree as ET

    try:
        entries = [(e.get("link1"), e.get("link2"), e.get("reason"))
                   for e in ET.parse(path).getroot().iter("disable_collisions")]  # fmt: skip
    except (ET.ParseError, OSError) as exc:
        return f"unreadable: {exc}"
    links = _links(model, collision)
    parent = {name: p for name, _, p in links}
    link_of = [model.frames[g.parentFrame].name for g in collision.geometryObjects]
    probe = collision.copy()
    probe.removeAllCollisionPairs()
    index: dict[tuple[str, str, str], list[int]] = {}
    for l1, l2, reason in entries:
        if l1 not in parent or l2 not in parent:
            return f"pair ({l1}, {l2}) names a link without collision geometry"
        if reason == "Adjacent":
            if parent[l1] != l2 and parent[l2] != l1:
                return f"({l1}, {l2}) is not a parent and child"
            continue
        if reason not in ("Default", "Always"):
            return f"({l1}, {l2}) has reason {reason!r}"
        ids = index.setdefault((l1, l2, reason), [])
        for i in range(len(link_of)):
            for j in range(i + 1, len(link_of)):
                if {link_of[i], link_of[j]} == {l1, l2}:
                    probe.addCollisionPair(pin.CollisionPair(i, j))
                    ids.append(len(probe.collisionPairs) - 1)
    if not index:
        return None
    data, gdata = model.createData(), pin.GeometryData(probe)
    q_ref = np.asarray(q_ref, dtype=float)
    checks = [("Default", q_ref)] + [
        ("Always", q) for q in _random_configurations(model, q_ref, SAMPLES, 0)[:SPOT_CHECKS]
    ]
    for reason, q in checks:
        pin.computeCollisions(model, data, probe, gdata, q, False)
        res = gdata.collisionResults
        for (l1, l2, r), ids in index.items():
            if r == reason and not any(res[p].isCollision() for p in ids):
                return f"({l1}, {l2}) is marked {reason} but does not collide there"
    return None


def generated_srdf(
    name: str, urdf: Path, model: pin.Model, collision: pin.GeometryModel, q_ref: np.ndarray
) -> Path:
    """The generated SRDF of a URDF: from the cache, or generated and stored there.

    A cache folder that cannot be written gets the file in the system's temporary folder
    instead (logged), so the robot still checks its self pairs and the path stays valid for
    this session.

    Args:
        name: robot name (written in the file).
        urdf: the URDF file (its text is part of the key).
        model, collision: the models built from it.
        q_ref: (nq,) the reference configuration of the "Default" test.

    Returns:
        The SRDF file's path.
    """
    from .cover_cache import cache_dir

    digest = _key(urdf, collision)
    path = cache_dir() / "srdf" / f"{digest}.srdf"
    if path.is_file():
        why = _spot_check(path, model, collision, q_ref)
        if why is None:
            return path
        log.warning("the cached generated SRDF %s fails a spot check (%s): rebuilding it", path,
                    why)  # fmt: skip
    pairs = disabled_pairs(model, collision, q_ref)
    text = srdf_text(
        name,
        pairs,
        f"generated by wosmanip ({SRDF_FORMAT}) for {Path(urdf).name}: adjacent links, pairs "
        f"colliding at the reference configuration and at all {SAMPLES} random ones",
    )
    for folder in (path.parent, Path(tempfile.gettempdir()) / "wosmanip-srdf"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(
                "w", dir=folder, prefix=digest[:16], suffix=".tmp", delete=False
            ) as tmp:
                tmp.write(text)
            target = folder / path.name
            os.replace(tmp.name, target)
            return target
        except OSError as exc:  # a read-only home: the temporary folder still works
            log.warning("cannot write the generated SRDF in %s: %s", folder, exc)
    raise WosmanipError(
        f"cannot write the generated SRDF of {Path(urdf).name} in {path.parent} or the "
        "temporary folder; set WOSMANIP_CACHE_DIR to a writable folder, or pass srdf="
    )
