"""Leaving near contact: a certified chain of exact safe balls that opens every near pair.

Grasp goals sit a few millimetres from the object and the shelf around it, where the certified
balls are a few milliradians wide and a random step almost always closes some pair. The chains
here step along chosen joint directions instead. For a pair with closest points p (robot) and p'
(obstacle, or another link), d = |p - p'| and, to first order, ∂d/∂q = n^T (J_p - J_p'),
n = (p - p')/d, with J the point Jacobians (J_p' = 0 for an obstacle). Over the pairs within a
band of the closest one, with ĝ_i the normalized gradients, the direction is the desired one c
projected onto the cone where no near pair closes: v = argmin |v - c|² subject to ĝ_i · v >= 0,
a non-negative least-squares problem in the dual (v = c + Σ λ_i ĝ_i, λ >= 0). The desired c is

- "open": the mean of the ĝ_i, away from every near pair at once;
- "guided": a given direction, say backing the gripper out along its approach axis, or heading
  for the other end of the problem. A grasped object between two fingers admits no opening
  direction (moving away from one finger closes the other), but sliding out along it keeps
  both pairs.

Each step is step_fraction times the exact safe radius of the current node
(``ExactDistance.clearance``), so every chain edge lies in a safe ball whatever the linearisation
says; the linear program only chooses where to go.

The chain stops once the compiled (fast) distance alone reads ``open_radius``, the exact radius
reaches it, a step fails to open the pairs (t <= 0), a step's two balls no longer certify it in
floating point (radii of a few ulps of q, near contact), or ``max_steps`` is spent.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import nnls

from ._escape_kernels import pair_gradients

if TYPE_CHECKING:  # the planner never imports Pinocchio or Coal itself; its caller passes them
    from ..robot.distance import ExactDistance, Witness

__all__ = ["EscapeChain", "escape_chain", "escape_direction"]

#: Pinocchio data the escape directions compute Jacobians in, per robot (overwritten each time).
_JACOBIAN_DATA: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: Per robot, the geometries' parent joints and the joints' planning-column masks.
_SUPPORT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class EscapeChain:
    """A chain of safe balls from a near-contact configuration outward.

    Attributes:
        nodes: (k + 1, n) configurations, the first the one escaped from [rad].
        radii: (k + 1,) their certified safe radii [rad].
        exact_queries: exact distance queries made.
        reason: why the chain stopped.
    """

    nodes: NDArray[np.float64]
    radii: NDArray[np.float64]
    exact_queries: int
    reason: str


def _support_masks(robot) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Per collision geometry, its parent joint; per Pinocchio joint j, which planning joints
    move it (1.0) or not (0.0), shape (njoints, n): the columns ``getJointJacobian`` keeps."""
    cached = _SUPPORT.get(robot)
    if cached is None:
        model = robot.model
        parents = np.array([int(g.parentJoint) for g in robot.collision_model.geometryObjects],
                           dtype=np.intp)  # fmt: skip
        owner = {}
        for k in range(1, model.njoints):
            for v in range(model.idx_vs[k], model.idx_vs[k] + model.nvs[k]):
                owner[v] = k
        cols = [owner[int(v)] for v in robot.v_index]
        masks = np.zeros((model.njoints, robot.dim))
        for j in range(1, model.njoints):
            support = set(model.supports[j])
            masks[j] = [1.0 if k in support else 0.0 for k in cols]
        cached = _SUPPORT[robot] = (parents, masks)
    return cached


def _pair_gradients(robot, data, witnesses: list[Witness]) -> NDArray[np.float64]:
    """∂d/∂q (m, n) of the witnessed pairs at the configuration of ``data`` (whose
    ``computeJointJacobians`` has run), all at once (module docstring): with Pinocchio's
    world-frame Jacobians, a point p moving with joint j has J_p = J_lin - [p]x J_ang over the
    planning joints that move j, so n·J_p = n·J_lin - (n x p)·J_ang; a zero-length pair gets a
    zero gradient (compiled, ``_escape_kernels.pair_gradients``)."""
    parents, masks = _support_masks(robot)
    jac = np.ascontiguousarray(np.asarray(data.J)[:, robot.v_index])
    p1 = np.array([w.point_first for w in witnesses], dtype=float).reshape(-1, 3)
    p2 = np.array([w.point_second for w in witnesses], dtype=float).reshape(-1, 3)
    joint1 = parents[[w.first for w in witnesses]]
    joint2 = np.array([parents[w.second] if w.self_pair else 0 for w in witnesses], dtype=np.intp)
    return pair_gradients(jac, p1, p2, joint1, joint2, masks)


def escape_direction(
    exact: ExactDistance,
    q: NDArray[np.float64],
    band: float,
    guide: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], float]:
    """A unit joint direction out of near contact (module docstring).

    Args:
        exact: exact distances.
        q: configuration, shape (n,) [rad].
        band: pairs within this of the closest one count as near [m].
        guide: None: open every near pair; a joint direction c (n,): go as far along c as
            possible without closing any near pair.

    Returns:
        (v (n,) unit vector, score): the smallest normalized opening rate min_i ĝ_i · v for
        "open" (>= 0: no near pair closes to first order), or c · v / |c| for a guide (> 0:
        progress without closing a pair). v is zeros and the score -inf when there is none.
    """
    import pinocchio as pin

    robot = exact.robot
    # Hull witnesses: the direction is only a choice (the step is certified by the exact
    # radius), and hulls are cheaper to measure than meshes.
    witnesses = exact.witnesses(q, band, hull=True)
    if not witnesses:
        return np.zeros(robot.dim), -np.inf
    data = _JACOBIAN_DATA.get(robot)
    if data is None:  # one scratch per robot: a new Data costs more than the Jacobians
        data = _JACOBIAN_DATA[robot] = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, robot.configuration(q))
    grads = _pair_gradients(robot, data, witnesses)
    norms = np.linalg.norm(grads, axis=1)
    keep = norms > 1e-12
    if not np.any(keep):
        return np.zeros(robot.dim), -np.inf
    g = grads[keep] / norms[keep, None]
    c = g.mean(axis=0) if guide is None else np.asarray(guide, dtype=float)
    norm_c = float(np.linalg.norm(c))
    if not norm_c > 1e-12:
        return np.zeros(robot.dim), -np.inf
    c = c / norm_c
    lam, _ = nnls(g.T, -c)
    v = c + g.T @ lam
    norm = float(np.linalg.norm(v))
    if norm <= 1e-9:
        return np.zeros(robot.dim), -np.inf
    v = v / norm
    score = float(np.min(g @ v)) if guide is None else float(c @ v)
    return v, score


def escape_chain(
    exact: ExactDistance,
    fast,
    q0: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    *,
    radius0: float,
    open_radius: float = 0.02,
    step_fraction: float = 0.9,
    band: float = 0.02,
    max_steps: int = 100,
    guide: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    step_radii: float = 0.0,
    patience: int = 0,
    dive: float = 0.0,
    deadline: float | None = None,
) -> EscapeChain:
    """Grow a certified chain from q0 out of near contact (module docstring).

    Args:
        exact: exact distances of the robot in its scene.
        fast: batched compiled clearance, points (m, n) -> (m,) [rad].
        q0: the near-contact configuration, shape (n,), inside the box [rad].
        lower, upper: joint box; each node is projected into it, which keeps it in the ball.
        radius0: certified safe radius at q0 (> 0), [rad].
        open_radius: stop once a node's fast or exact radius reaches this, [rad].
        step_fraction: step as a fraction of the current safe radius, in (0, 1).
        band: pairs within this of the closest one are opened together, [m].
        max_steps: most steps.
        guide: None opens every near pair at each step; a function q -> joint direction c (n,)
            makes progress along c without closing a near pair.
        step_radii: > step_fraction tries a step this many safe radii long first, kept when
            the two balls certify it (|q' - q| < r + r'); else (or 0) step_fraction·r.
        patience: > 0 stops a chain from a root that is nearly open (``radius0`` at least
            half ``open_radius``) once its largest radius has not grown by 1 % over this many
            steps (reason "no progress"); 0, or a root deeper in contact, never stops.
        dive: > 0 stops a chain before a node whose radius is below this fraction of the
            chain's largest radius so far (reason "closing in on contact"); 0 never stops.
        deadline: a ``time.monotonic()`` time [s]; no step starts after it (the chain so
            far is kept, with reason "time budget"). None: no deadline.
    """
    nodes, radii = [np.array(q0, dtype=float)], [float(radius0)]
    queries = 0
    reason = f"{max_steps} steps"
    # A root deep in contact (a grasp inside a cage) crawls out over plateaus of one radius,
    # and a long chain is worth its steps there: the tree would take longer. From a nearly
    # open root, a chain that does not widen its ball wanders on the spot.
    patient = patience > 0 and radius0 >= 0.5 * open_radius
    best, best_step = float(radius0), 0
    for step in range(max_steps):
        if patient and step - best_step >= patience:
            reason = f"no progress in {patience} steps"
            break
        if deadline is not None and time.monotonic() >= deadline:
            reason = "time budget"
            break
        q, r = nodes[-1], radii[-1]
        v, score = escape_direction(exact, q, band, None if guide is None else guide(q))
        queries += 1
        if not (score > 1e-9 if guide is not None else score >= 0):
            reason = "no direction keeps every near pair open"
            break
        r_next = -1.0
        if step_radii > step_fraction:
            nxt = np.clip(q + step_radii * r * v, lower, upper)
            r_fast = float(fast(nxt[None])[0])
            r_exact = exact.clearance(nxt)
            queries += 1
            r_next = max(r_fast, r_exact)
            if not float(np.linalg.norm(nxt - q)) < r + r_next:
                r_next = -1.0
        if r_next < 0:
            nxt = np.clip(q + step_fraction * r * v, lower, upper)
            r_fast = float(fast(nxt[None])[0])
            r_exact = exact.clearance(nxt)
            queries += 1
            r_next = max(r_fast, r_exact)
        if not r_next > 0:
            reason = "the step closed a pair"
            break
        # Such a chain is heading into contact: its radii shrink about geometrically from
        # there, and the rest of its steps (hundreds, to radii of 1e-17 rad) buy the tree
        # nothing but balls too small to grow from.
        if r_next < dive * best:
            reason = "closing in on contact"
            break
        # A chain that closes in on contact shrinks its radii geometrically; near 1e-16 rad the
        # rounding of q + step is as large as the step, and the two balls no longer certify it.
        if not float(np.linalg.norm(nxt - q)) < r + r_next:
            reason = "the step is below the rounding of q"
            break
        nodes.append(nxt)
        radii.append(r_next)
        if r_next > 1.01 * best:
            best, best_step = r_next, step + 1
        if r_fast >= open_radius or r_exact >= open_radius:
            reason = "open"
            break
    return EscapeChain(np.array(nodes), np.array(radii), queries, reason)
