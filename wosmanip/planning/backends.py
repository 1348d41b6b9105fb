"""C-space distance backends of ``plan_robot``: the ``DISTANCES`` registry, the default choice
and the domain each builds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import InvalidInputError
from ..robot.model import cover_settings

if TYPE_CHECKING:
    from ..domains.base import Domain
    from ..robot.model import Robot
    from ..scene.scene import Scene


def _ik_points(conservative: bool) -> Callable[[Robot, Scene], Domain]:
    def build(robot: Robot, scene: Scene) -> Domain:
        from ..domains.ik_points import IKPointsDomain

        return IKPointsDomain.from_robot(robot, scene, conservative=conservative)

    return build


def _ik_points_apply(robot: Robot, scene: Scene) -> bool:
    from ..domains.ik_points import IKPointsDomain

    return IKPointsDomain.applies(robot, scene)


def _lipschitz(robot: Robot, scene: Scene) -> Domain:
    from ..domains.lipschitz import LipschitzDomain

    return LipschitzDomain(robot, scene)


def _spheres(robot: Robot, scene: Scene) -> Domain:
    from ..domains.spheres import SphereCoverDomain

    cover = cover_settings(robot)  # a named robot's own balls and spacing, else the defaults
    return SphereCoverDomain(robot, scene, max_spheres=cover.spheres, cover_spacing=cover.spacing,
                             pair_tables=cover.pair_tables)  # fmt: skip


def _any_robot(robot: Robot, scene: Scene) -> bool:
    return True


@dataclass(frozen=True, kw_only=True)
class DistanceBackend:
    """A C-space distance backend of ``plan_robot``: one entry of ``DISTANCES``.

    Attributes:
        description: what it computes.
        lower_bound: whether its clearance is a proven lower bound on the C-space distance to
            collision [rad]. Only then can a path be certified (``PlanResult.certified``).
        build: (robot, scene) -> its domain (imports its module on first use).
        applies: (robot, scene) -> whether ``build`` can make the domain of this robot in
            this scene (the IK points need a planar RR arm and one point obstacle).
        requirement: what ``applies`` asks, for the error when it does not hold.
    """

    description: str
    lower_bound: bool
    build: Callable[[Robot, Scene], Domain]
    applies: Callable[[Robot, Scene], bool] = _any_robot
    requirement: str = ""


#: C-space distance backends: name -> what it is, whether it is a proven lower bound, and how
#: to build it. The CLI's ``--distance`` choices and the errors come from here; a new backend
#: is one more entry.
DISTANCES: dict[str, DistanceBackend] = {
    "ik": DistanceBackend(
        description="the paper's: distance to 200 IK points on the RR arm's collision curve "
        "(point obstacles only); overestimates by up to half the point spacing",
        lower_bound=False,
        build=_ik_points(conservative=False),
        applies=_ik_points_apply,
        requirement="a planar 2-joint arm and one point obstacle in its plane (the RR arm)",
    ),
    "ik-conservative": DistanceBackend(
        description="the same 200 IK points less half their largest arc spacing: a proven "
        "lower bound (RR arm and point obstacles only)",
        lower_bound=True,
        build=_ik_points(conservative=True),
        applies=_ik_points_apply,
        requirement="a planar 2-joint arm and one point obstacle in its plane (the RR arm)",
    ),
    "lipschitz": DistanceBackend(
        description="exact Coal task distance divided by the global Lipschitz constant K",
        lower_bound=True,
        build=_lipschitz,
    ),
    "spheres": DistanceBackend(
        description="compiled conservative sphere cover with per-sphere Lipschitz bounds",
        lower_bound=True,
        build=_spheres,
    ),
}

#: ``default_distance`` takes the first of these that applies.
DEFAULT_DISTANCES = ("ik-conservative", "spheres")


def default_distance(robot: Robot, scene: Scene) -> str:
    """The backend a robot plans with by default: the first of ``DEFAULT_DISTANCES`` that
    applies, so the conservative IK points for a planar RR arm among point obstacles (the
    paper's set-up), the sphere cover otherwise. The choice depends on the model, not on how
    it was named: robots/rr.urdf by path gets the same default as "rr"."""
    return next(name for name in DEFAULT_DISTANCES if DISTANCES[name].applies(robot, scene))


def distance_backend(distance: str) -> DistanceBackend:
    """The entry of ``DISTANCES`` named ``distance``.

    Raises:
        InvalidInputError: for a name that is not in ``DISTANCES``.
    """
    backend = DISTANCES.get(distance)
    if backend is None:
        raise InvalidInputError(
            f"unknown distance {distance!r}; choose one of {sorted(DISTANCES)}",
            name="distance",
            value=distance,
        )
    return backend


def make_domain(robot: Robot, scene: Scene, distance: str) -> Domain:
    """The C-space domain of ``robot`` among the obstacles of ``scene``.

    Args:
        robot: the robot.
        scene: its obstacles.
        distance: one of ``DISTANCES``.

    Raises:
        InvalidInputError: for an unknown backend, or one that does not apply to this robot
            and scene (the IK points on anything but the RR arm among point obstacles).
    """
    backend = distance_backend(distance)
    try:
        return backend.build(robot, scene)
    except InvalidInputError as exc:
        if backend.applies(robot, scene):
            raise
        usable = sorted(k for k, b in DISTANCES.items() if b.applies(robot, scene))
        raise InvalidInputError(
            f"distance {distance!r} needs {backend.requirement} ({exc}); for robot "
            f"{robot.name!r} in this scene use one of {usable}",
            name="distance",
            value=distance,
        ) from exc
