"""The guided planner's ascent (``wosmanip.planner.guided``): WoS gradient ascent through
sub-goal balls on a certified guide, each step certified by the guide's radius function.

The path is built in sections, each labelled: ``WOS`` (gradient steps), ``JOIN`` (the straight
join into a guide ball reached), ``NEAR`` (the guide followed where it runs through near
contact, where the walks' compiled distance cannot see) and ``FALLBACK`` (the guide or a
certified chain where an ascent to a sub-goal failed).
"""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np
from numpy.typing import NDArray

from ..box import Box
from ..errors import TimeBudgetExceeded, WosmanipWarning
from ..goals import GoalBall
from ..walk.walker import Walker
from .certify import certified_chain

__all__ = ["FALLBACK", "JOIN", "NEAR", "WOS", "SubgoalAscent"]

#: Sections of the path: the guide through near contact, an ascent that fell back to the guide,
#: WoS steps, and the join into a guide ball.
NEAR, FALLBACK, WOS, JOIN = "near_contact", "fallback", "wos", "join"


class SubgoalAscent:
    """WoS gradient ascent through sub-goal balls on a certified guide (module docstring)."""

    def __init__(self, domain, radius, guide_w, guide_r, box, walk, planner, budget_left,
                 importance=True):  # fmt: skip
        self.domain, self.radius = domain, radius
        self.guide_w, self.guide_r = guide_w, guide_r
        # What the walks see: the compiled distance alone (the guide's radii may be exact ones).
        self.guide_fast = np.asarray(domain.clearance(guide_w), dtype=float)
        self.lo, self.hi = np.asarray(box.lower, float), np.asarray(box.upper, float)
        # The walks see the joint limits as Neumann walls: the limits are kept by clipping the
        # steps, not by u = 0 there.
        self.walk_box = Box(box.lower, box.upper, reflecting=True)
        self.walk = dataclasses.replace(walk, importance=True) if importance else walk
        self.planner = planner
        self.budget_left = budget_left
        cum = np.linalg.norm(np.diff(guide_w, axis=0), axis=1)
        self.cum = np.concatenate([[0.0], np.cumsum(cum)])
        self.n_estimates = self.n_walks = self.n_fallbacks = self.n_walk_steps = 0
        self.fallback_reasons: dict[str, int] = {}
        self.walk_seconds = 0.0

    def run(self) -> tuple[NDArray[np.float64], NDArray[np.float64], list[str]]:
        g, gr = self.guide_w, self.guide_r
        last = len(g) - 1
        path, radii, kinds = [g[0].copy()], [float(gr[0])], []
        p = 0  # the path is at guide node p
        gf, wmin = self.guide_fast, self.planner.wos_min_radius
        while p < last:
            if gf[p] < wmin or gf[p + 1] < wmin:
                p = self._follow(p, p + 1, path, radii, kinds, NEAR)
                continue
            j = self._subgoal(p)
            reached = None
            # A sub-goal the walks cannot reach (none arrives, or the ascent runs into near
            # contact) is replaced by one halfway to it, down to the next guide node.
            while reached is None and self.budget_left() > 0:
                reached = self._ascend(p, j, path, radii, kinds)
                if reached is None and j == p + 1:
                    break
                j = p + max(1, (j - p) // 2)
            if reached is not None:
                p = reached
                continue
            self.n_fallbacks += 1
            p = self._rejoin(p, j, path, radii, kinds)
        return np.array(path), np.array(radii), kinds

    def _subgoal(self, p: int) -> int:
        """The farthest guide node within ``lookahead`` of node p along the guide (at most
        ``lookahead_radii`` safe radii of node p: walks that must cross many balls are slow),
        before the guide enters near contact again."""
        reach = min(self.planner.lookahead, self.planner.lookahead_radii * self.guide_fast[p])
        j = p + 1
        while (
            j + 1 < len(self.guide_w)
            and self.cum[j + 1] - self.cum[p] <= reach
            and self.guide_fast[j + 1] >= self.planner.wos_min_radius
        ):
            j += 1
        return j

    def _follow(self, p, j, path, radii, kinds, kind) -> int:
        for k in range(p + 1, j + 1):
            path.append(self.guide_w[k].copy())
            radii.append(float(self.guide_r[k]))
            kinds.append(kind)
        return j

    def _ascend(self, p, j, path, radii, kinds) -> int | None:
        """Climb u of the sub-goal ball of node j from guide node p; the guide node whose ball
        the path entered, or None (the steps taken are then undone)."""
        g, gr = self.guide_w, self.guide_r
        target = self._walker(GoalBall(g[j], self.planner.subgoal_fraction * gr[j]))
        why = "ascent_steps spent"
        mark = len(path)  # kinds has one entry fewer: one per segment
        q, d = path[-1].copy(), radii[-1]
        for step in range(self.planner.ascent_steps):
            # Entering the ball of a guide node at or beyond the sub-goal: join it straight.
            ahead = np.arange(j, len(g))
            inside = ahead[np.linalg.norm(g[ahead] - q, axis=1) < gr[ahead]]
            if inside.size:
                k = int(inside.max())
                path.append(g[k].copy())
                radii.append(float(gr[k]))
                kinds.append(WOS if step else JOIN)
                return k
            if d < self.planner.wos_min_radius:
                why = "near contact"
                break
            if self.budget_left() <= 0:
                why = "time budget"
                break
            direction, why = self._direction(q, target)
            if direction is None:
                break
            step = self._step(q, d, direction)
            if step is None:
                why = "step not certified"
                break
            for x, r in zip(*step, strict=True):
                path.append(x)
                radii.append(r)
                kinds.append(WOS)
            q, d = path[-1].copy(), radii[-1]
        del path[mark:], radii[mark:], kinds[mark - 1 :]
        self.fallback_reasons[why] = self.fallback_reasons.get(why, 0) + 1
        return None

    def _step(self, q, d, direction):
        """A certified gradient step from q: ``step_radii`` safe radii long, certified by a
        chain of balls, else ``step_fraction`` of the radius (inside q's own ball); returns the
        points after q and their radii, or None."""
        for length in (self.planner.step_radii * d, self.planner.step_fraction * d):
            s = min(self.planner.step_max, length)
            x = np.clip(q + s * direction, self.lo, self.hi)
            if s < d:
                r = float(self.radius(x[None])[0])
                if r > 0:  # cannot fail for a lower-bound distance; guards a wrong one
                    return [x], [r]
                return None
            chain = certified_chain(self.radius, q, x, d, None, max_points=16)
            if chain is not None:
                return list(chain[0][1:]), [float(r) for r in chain[1][1:]]
        return None

    def _walker(self, goal: GoalBall) -> Walker:
        """The walks toward one sub-goal, prepared once for the whole ascent to it."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", WosmanipWarning)  # as for its estimates
            return Walker(self.domain, goal, self.walk, box=self.walk_box)

    def _direction(self, q, target: Walker) -> tuple[NDArray[np.float64] | None, str]:
        """Unit WoS gradient of the sub-goal's potential (``target``'s) at q, or None and why
        not."""
        # The walks see the compiled distance only; near contact (where the path's radius
        # comes from the exact distance) their shell would end them at once.
        if float(self.domain.clearance(q[None])[0]) < self.planner.wos_min_radius:
            return None, "near contact"
        t = time.perf_counter()
        est = None
        # A zero gradient (no walk reached the sub-goal) gets more walks, merged, up to
        # ``max_walks`` (default 4 batches): the estimate stays unbiased, only its variance falls.
        budget = self.planner.max_walks or 4 * self.walk.n_walks
        # The budget holds inside an estimate too: its walks stop between batches.
        left = self.budget_left()
        deadline = time.monotonic() + max(left, 0.0) if np.isfinite(left) else None
        while est is None or est.stats.n_walks < budget:
            offset = self.n_estimates * self.walk.n_walks
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", WosmanipWarning)
                    est = target.estimate(q, walk_offset=offset, previous=est,
                                          deadline=deadline)  # fmt: skip
            except TimeBudgetExceeded as exc:
                done = 0 if exc.partial is None else exc.partial.stats.n_walks
                self.n_estimates += 1
                self.n_walks += done - (0 if est is None else est.stats.n_walks)
                self.walk_seconds += time.perf_counter() - t
                return None, "time budget"
            except KeyboardInterrupt as exc:  # count the walks that ran before Ctrl-C
                self.n_estimates += 1
                self.n_walks += int(getattr(exc, "walks_done", 0))
                self.walk_seconds += time.perf_counter() - t
                raise
            self.n_estimates += 1
            self.n_walks += self.walk.n_walks
            norm = float(np.linalg.norm(est.gradient))
            if np.isfinite(norm) and norm > 0:
                break
        self.walk_seconds += time.perf_counter() - t
        self.n_walk_steps += est.stats.total_steps
        if not (np.isfinite(norm) and norm > 0):
            return None, "no walk reached the sub-goal"
        return est.gradient / norm, ""

    def _rejoin(self, p, j, path, radii, kinds) -> int:
        """After a failed ascent (the path is back at guide node p): a straight certified chain
        to node j, else the guide itself."""
        chain = certified_chain(self.radius, path[-1], self.guide_w[j], radii[-1],
                                float(self.guide_r[j]))  # fmt: skip
        if chain is not None:
            pts, rad = chain
            for x, r in zip(pts[1:], rad[1:], strict=True):
                path.append(x.copy())
                radii.append(float(r))
                kinds.append(FALLBACK)
            return j
        return self._follow(p, j, path, radii, kinds, FALLBACK)
