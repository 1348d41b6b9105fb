"""Planner settings: the strategy, step sizes, stopping rules, the guide and budgets."""

from __future__ import annotations

from dataclasses import dataclass, field

from .._validate import positive, positive_int
from ..errors import InvalidInputError
from .ball_tree import TreeSettings

__all__ = ["PlannerSettings"]


#: Planning strategies (``PlannerSettings.strategy``).
STRATEGIES = ("ascent", "guided")


@dataclass(frozen=True, kw_only=True)
class PlannerSettings:
    """Settings of planning on the WoS potential.

    The step is q_{k+1} = q_k + s·∇u/|∇u| with s = min(step_max, step_fraction·d(q_k)), where d is
    the safe radius at q_k (obstacles and every joint-limit face). step_fraction < 1 keeps every
    segment strictly inside the safe ball it starts from.

    ``strategy`` "ascent" climbs the potential of the goal itself (``wosmanip.planner.plan``, the
    paper's planner); "guided" climbs it through sub-goals on a certified ball-tree guide, for
    goals hidden behind obstacles (``wosmanip.planner.guided``). The guided strategy keeps the
    joint limits by clipping the steps, so there d is the obstacle clearance alone.

    Attributes:
        strategy: "ascent" or "guided".
        step_max: nominal step s_ub, [rad] (or the configuration unit).
        step_fraction: fraction of the safe radius a step may take, in (0, 1).
        max_steps: gradient steps before giving up with status "max_steps".
        time_budget: wall-clock budget, [s]; status "timeout" when exceeded.
        stall_window: steps over which the distance to the goal must improve.
        stall_tolerance: least improvement of the distance to the goal over the window, [rad].
        gradient_retries: fresh redraws of a zero or non-finite gradient before "no_gradient".
        max_walks: walk budget of one gradient estimate. Above the walk settings' n_walks, an
            estimate whose direction is zero or less certain than ``target_direction_se`` gets
            n_walks more walks at a time (merged, not restarted) until it is certain enough or
            the budget is spent. None means no adaptation.
        target_direction_se: angular standard error a direction must reach, [rad].
        progress: show a progress bar (steps done, distance to the goal) on stderr.
        tree: settings of the certified ball-tree guide ("guided").
        open_radius: a start or goal whose safe radius is below this gets escape chains, which
            stop once a node reaches it, [rad] ("guided"). A grasp deep in a shelf leaves it
            along a chain that long (0.1 rad of clearance is out of the shelf on the MBM
            problems); stopping at a few millimetres leaves the tree to crawl out through
            balls of the conservative compiled distance.
        escape_steps: most steps of one escape chain ("guided").
        escape_step_radii: an escape step first tries this many safe radii, kept when the
            balls of its two ends certify it; else (or 0) ``step_fraction`` of one radius
            ("guided"; ``wosmanip.planner.escape.escape_chain``). The two balls certify up to
            about 2 radii where the radius grows along the chain. On the chains of 23 shared
            MBM problems, 1.8 made 32% fewer exact queries than 0 (and 54 of 99 chains opened
            against 49), and 3 made 50% more (each long step failed and cost a query); on 12
            of them 1.95 made 11% fewer than 1.8.
        escape_patience: an escape chain from a nearly open root (a safe radius at least half
            ``open_radius``) stops once its largest radius has not grown by 1 % over this many
            steps ("guided"; 0: never). From such a root (a UR5 grasp in a box, 0.06 rad) a
            chain between two fingers that straddle the object wanders on the spot for the rest
            of its ``escape_steps``. A root deeper in contact (a Panda grasp in the cage, 0.003
            rad) crawls out over plateaus of one radius, and its long chains save the tree more
            time than they take: applied to every root, 40 steps made the Panda's cage plans
            2.9 times slower. With 40 from nearly open roots, side by side at 10 s, the UR5's
            median escape took 0.098 s instead of 0.137 (median plan time ratio 0.93, 70 of
            70 both), and 62 of the Panda's 63 plans were the same.
        escape_dive: an escape chain stops before a node whose safe radius is below this
            fraction of the chain's largest radius so far, in [0, 1) ("guided"; 0: never). A
            chain that turns into contact shrinks its radii about geometrically and ran on to
            ``escape_steps`` at radii down to 1e-17 rad, balls the tree cannot grow from.
        escape_first_open: grow the escape chains of a start or goal in order (open every
            near pair, back out along the approach axis, head for the other end) only until one
            reaches ``open_radius``; False (the default) grows all of them ("guided"). True
            plans faster and longer: on 23 of the shared MBM problems the median plan took
            1.10 s instead of 1.49 s, with a median length of 5.03 rad instead of 4.65 (the
            chain toward the other end, skipped once the retreat opened, gives the shorter way
            out, and shortcuts cannot straighten the near-contact piece).
        tree_restart: the guide's tree search gets this share of the budget first [s]; one
            that has not connected by then starts again (same roots and escape chains, another
            seed) with twice the share, until the budget is spent ("guided"). 0: one search
            with the whole budget. Searches that connect within the first share are those of a
            single search, bit for bit. On the five slowest shared MBM problems (three cages,
            two under-table picks) 5 s solved all five in 2.6 to 46 s; one search left a cage
            unconnected after 60 s, and 2 s shares made an under-table pick take 27 s. A
            search whose trees fill up (``TreeSettings.max_nodes``) with budget left starts
            again in the same way.
        guide_spheres: balls of the sphere cover that measures the certified guide: the
            escape chains' compiled radii, the trees, the certification of the ascent's steps and
            the shortcuts ("guided", sphere-cover domains; 0: the walks' own cover). The walks
            keep their coarser cover: their balls only need to be inside the free space, and a
            query there costs about 40% less near contact. A finer cover reads more of the
            narrow gaps: on three shared MBM cages the 128-ball cover read negative at the
            grasps and along the arm over the cage's front bar (7 mm of exact clearance), and
            cages 3, 8 and 9 took 7.6 s, 32 s and more than 60 s; with the 256-ball guide cover
            2.1, 14.6 and 2.1 s (``demos/mbm_before_after.py``, side by side).
        exact_below: compiled radius under which the exact distance is asked in the ascent's
            certified chains (its steps and rejoins; the shortcuts use the compiled distance
            alone), [rad] ("guided").
        max_exact: exact queries allowed to those chains ("guided").
        wos_min_radius: the ascent runs where the guide's safe radius is at least this; closer
            to contact the path follows the guide's balls, [rad] ("guided").
        lookahead: a sub-goal lies at most this far ahead along the guide, [rad] ("guided").
        lookahead_radii: ... and at most this many safe radii of the guide node the ascent
            leaves from: walks that must cross many balls take many steps ("guided").
        step_radii: a guided-ascent step is this many safe radii long, certified by a chain of
            balls (else ``step_fraction`` of one radius) ("guided").
        subgoal_fraction: radius of a sub-goal ball over its guide node's safe radius, in
            (0, 1] ("guided").
        ascent_steps: gradient steps toward one sub-goal before the fallback ("guided").
        wos_share: a guided path counts as found by the ascent (``PlanMethod.GUIDED_ASCENT``)
            when gradient steps make at least this share of its length outside near contact;
            else by the tree (``PlanMethod.TREE``), the fallback ("guided").
        ascent: climb the WoS potential along the guide; False returns the shortcut guide
            itself, the certified ball-tree design without WoS, for comparison ("guided").
        simplify: certified shortcutting of the guide and of the path ("guided").
        simplify_attempts: shortcut tries per pass.
        simplify_time: wall-clock bound of one shortcut pass, [s]; the attempts, not the
            clock, end it normally, so a seed gives the same path on any machine.
    """

    strategy: str = "ascent"
    step_max: float = 0.1
    step_fraction: float = 0.5
    max_steps: int = 2_000
    time_budget: float = float("inf")
    stall_window: int = 100
    stall_tolerance: float = 1e-3
    gradient_retries: int = 3
    max_walks: int | None = None
    target_direction_se: float = 0.35
    progress: bool = False
    tree: TreeSettings = field(default_factory=TreeSettings)
    open_radius: float = 0.1
    escape_steps: int = 400
    escape_step_radii: float = 1.9
    escape_patience: int = 40
    escape_dive: float = 0.1
    escape_first_open: bool = False
    tree_restart: float = 5.0
    guide_spheres: int = 256
    exact_below: float = 5e-3
    max_exact: int = 2_000
    wos_min_radius: float = 6e-3
    lookahead: float = 0.5
    lookahead_radii: float = 4.0
    step_radii: float = 2.0
    subgoal_fraction: float = 0.9
    ascent_steps: int = 40
    wos_share: float = 0.9
    ascent: bool = True
    simplify: bool = True
    simplify_attempts: int = 150
    simplify_time: float = 10.0

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise InvalidInputError(
                f"strategy must be one of {list(STRATEGIES)}, got {self.strategy!r}",
                name="strategy",
                value=self.strategy,
            )
        if not isinstance(self.tree, TreeSettings):
            raise InvalidInputError(
                f"tree must be a TreeSettings, got {type(self.tree).__name__}",
                name="tree",
                value=self.tree,
            )
        for name in ("open_radius", "exact_below", "wos_min_radius", "lookahead",
                     "lookahead_radii", "step_radii", "simplify_time"):  # fmt: skip
            positive(getattr(self, name), name, allow_zero=name == "exact_below")
        positive_int(self.escape_steps, "escape_steps", minimum=0)
        positive_int(self.escape_patience, "escape_patience", minimum=0)
        if not 0.0 <= self.escape_dive < 1.0:
            raise InvalidInputError(
                f"escape_dive must lie in [0, 1), got {self.escape_dive!r}",
                name="escape_dive",
                value=self.escape_dive,
            )
        positive(self.escape_step_radii, "escape_step_radii", allow_zero=True)
        positive(self.tree_restart, "tree_restart", allow_zero=True)
        positive_int(self.max_exact, "max_exact", minimum=0)
        positive_int(self.guide_spheres, "guide_spheres", minimum=0)
        positive_int(self.ascent_steps, "ascent_steps")
        positive_int(self.simplify_attempts, "simplify_attempts", minimum=0)
        if not 0.0 <= self.wos_share <= 1.0:
            raise InvalidInputError(
                f"wos_share must lie in [0, 1], got {self.wos_share!r}",
                name="wos_share",
                value=self.wos_share,
            )
        if not 0.0 < self.subgoal_fraction <= 1.0:
            raise InvalidInputError(
                f"subgoal_fraction must lie in (0, 1], got {self.subgoal_fraction!r}",
                name="subgoal_fraction",
                value=self.subgoal_fraction,
            )
        positive(self.step_max, "step_max")
        if not 0.0 < self.step_fraction < 1.0:
            raise InvalidInputError(
                f"step_fraction must lie in (0, 1), got {self.step_fraction!r}",
                name="step_fraction",
                value=self.step_fraction,
            )
        positive_int(self.max_steps, "max_steps")
        positive(self.time_budget, "time_budget", allow_inf=True)
        positive_int(self.stall_window, "stall_window")
        positive(self.stall_tolerance, "stall_tolerance", allow_zero=True)
        positive_int(self.gradient_retries, "gradient_retries", minimum=0)
        if self.max_walks is not None:
            positive_int(self.max_walks, "max_walks")
        positive(self.target_direction_se, "target_direction_se")
