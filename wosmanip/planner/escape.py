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
reaches it, a step fails to open the pairs (t <= 0), or ``max_steps`` is spent.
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

if TYPE_CHECKING:  # the planner never imports Pinocchio or Coal itself; its caller passes them
    from ..robot.distance import ExactDistance, Witness

__all__ = ["EscapeChain", "escape_chain", "escape_direction"]

#: Pinocchio data the escape directions compute Jacobians in, per robot (overwritten each time).
_JACOBIAN_DATA: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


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


def _pair_gradient(robot, data, witness: Witness, joint_jacobians: dict) -> NDArray[np.float64]:
    """∂d/∂q (n,) of one witnessed pair at the configuration of ``data``.

    ``joint_jacobians`` caches each joint's Jacobian at this configuration: the near pairs of
    one step mostly share the hand's joints.
    """
    import pinocchio as pin

    geoms = robot.collision_model.geometryObjects
    diff = witness.point_first - witness.point_second
    norm = float(np.linalg.norm(diff))
    if norm <= 1e-12:
        return np.zeros(robot.dim)
    normal = diff / norm

    def point_jacobian(gi: int, point: NDArray[np.float64]) -> NDArray[np.float64]:
        jid = int(geoms[gi].parentJoint)
        if jid == 0:
            return np.zeros((3, robot.dim))
        jac = joint_jacobians.get(jid)
        if jac is None:
            jac = joint_jacobians[jid] = pin.getJointJacobian(
                robot.model, data, jid, pin.LOCAL_WORLD_ALIGNED
            )
        r = point - np.asarray(data.oMi[jid].translation)
        w = jac[3:]
        # r x w column by column, written out: np.cross's axis handling costs more than the
        # product (the same operations, so the same bits)
        cross = np.array(
            [r[1] * w[2] - r[2] * w[1], r[2] * w[0] - r[0] * w[2], r[0] * w[1] - r[1] * w[0]]
        )
        lin = jac[:3] - cross
        return lin[:, robot.v_index]

    jac = point_jacobian(witness.first, witness.point_first)
    if witness.self_pair:
        jac = jac - point_jacobian(witness.second, witness.point_second)
    return normal @ jac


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
    joint_jacobians: dict = {}
    grads = np.array([_pair_gradient(robot, data, w, joint_jacobians) for w in witnesses])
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
        deadline: a ``time.monotonic()`` time [s]; no step starts after it (the chain so
            far is kept, with reason "time budget"). None: no deadline.
    """
    nodes, radii = [np.array(q0, dtype=float)], [float(radius0)]
    queries = 0
    reason = f"{max_steps} steps"
    for _ in range(max_steps):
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
        nodes.append(nxt)
        radii.append(r_next)
        if r_fast >= open_radius or r_exact >= open_radius:
            reason = "open"
            break
    return EscapeChain(np.array(nodes), np.array(radii), queries, reason)
