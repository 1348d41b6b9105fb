"""WoS value and gradient estimates against exact solutions of -Δu + c·u = f.

Every comparison goes through ``tests.helpers.assert_within_se``: |estimate - exact| <= k·SE + bias,
with k = 4 and fixed seeds. The bias allowance covers the ε-shell only: a walk that stops within ε
of the boundary takes the boundary value there, which is off by at most ε·max|∇u| on the
boundary. With ε = 1e-6 this is ~1e-6 and negligible against the SE (~1e-3); it is allowed twice
over. A value bias b in the walk samples becomes a gradient bias of at most (W(R0)/C(R0))·b.

Point sources in n >= 4 have infinite variance (G_B ~ r^{2-n} is not square-integrable), so the
sample SE is itself heavy-tailed and typically too small. Calibration at N = 2·10^4 (value and every
gradient component, reseeded runs): n = 2, 3 gave sd(z) ≈ 1 and |z| < 2.8 over 40 seeds; n = 5, 7
gave mean z ≈ -0.7, sd(z) up to 1.7, and over 150 seeds of the worst case (n = 7, source in the
first ball) 1.3 % of runs had some |z| > 6, the largest 8.7. Those cases use k = 8 (a genuine bias,
such as a missing source term, shows up at |z| > 100) and silence the heavy-tail WosmanipWarning.
"""

from __future__ import annotations

import contextlib
import warnings

import numpy as np
import pytest

import wosmanip
from tests import exact
from tests.helpers import check_estimate, gradient_ratio

pytestmark = pytest.mark.filterwarnings("error::wosmanip.WosmanipWarning")

EPS = 1e-6
N_WALKS = 20_000  # plain sampling
N_WALKS_IS = 10_000  # importance sampling: 5-40x smaller variance per walk, ~2x the cost
DIMS = [2, 3, 5, 7]
SCREENINGS = [0.0, 1.0, 5.0]
K_HEAVY = 8.0  # n >= 4 point sources: see the module docstring


def _k_for_point_source(n: int) -> float:
    return 4.0 if n <= 3 else K_HEAVY


@contextlib.contextmanager
def _heavy_tails_expected(n: int):
    """Silence the heavy-tailed-weights warning where the point source's variance is infinite."""
    with warnings.catch_warnings():
        if n >= 4:
            warnings.simplefilter("ignore", wosmanip.WosmanipWarning)
        yield


def _point(n: int, r: float, seed: int) -> np.ndarray:
    return r * exact.directions_fixed(n, seed=seed)


def _settings(
    c: float, seed: int, *, importance: bool = False, n_walks: int | None = None, **kw
) -> wosmanip.WalkSettings:
    if n_walks is None:
        n_walks = N_WALKS_IS if importance else N_WALKS
    return wosmanip.WalkSettings(
        n_walks=n_walks, eps=EPS, screening=c, seed=seed, importance=importance, **kw
    )


# --------------------------------------------------------------------------- oracle self-checks
@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("c", SCREENINGS)
def test_oracle_annulus_solution_solves_the_pde_and_boundary_values(n, c):
    """The annulus oracle solves -Δu + cu = 0 with u(ρ) = 1, u(R) = 0, and u' is its derivative."""
    rho, big_r = 0.3, 1.0

    def u_of(x):
        return float(exact.annulus(np.linalg.norm(x), rho, big_r, n, c)[0])

    assert float(exact.annulus(rho, rho, big_r, n, c)[0]) == pytest.approx(1.0, abs=1e-12)
    assert float(exact.annulus(big_r, rho, big_r, n, c)[0]) == pytest.approx(0.0, abs=1e-12)
    for r in (0.4, 0.6, 0.85):
        x = _point(n, r, seed=1)
        u, du = exact.annulus(r, rho, big_r, n, c)
        assert -exact.fd_laplacian(u_of, x, h=1e-4) + c * u == pytest.approx(0.0, abs=2e-5)
        fd = exact.fd_gradient(u_of, x)
        np.testing.assert_allclose(exact.radial_field(x[None], du)[0], fd, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("n", [3, 5])
@pytest.mark.parametrize("c", [0.0, 1.0])
def test_oracle_exterior_goal_solution_solves_the_pde(n, c):
    """The exterior oracle (ρ/r)^{n-2} or r^{-ν}K_ν(μr) solves the PDE with u(ρ) = 1 and decays."""
    rho = 0.5

    def u_of(x):
        return float(exact.exterior_goal(np.linalg.norm(x), rho, n, c)[0])

    assert float(exact.exterior_goal(rho, rho, n, c)[0]) == pytest.approx(1.0, rel=1e-12)
    assert float(exact.exterior_goal(1e4, rho, n, c)[0]) < 1e-3
    x = _point(n, 1.2, seed=2)
    u, du = exact.exterior_goal(1.2, rho, n, c)
    assert -exact.fd_laplacian(u_of, x, h=1e-4) + c * u == pytest.approx(0.0, abs=2e-5)
    np.testing.assert_allclose(
        exact.radial_field(x[None], du)[0], exact.fd_gradient(u_of, x), rtol=1e-7
    )


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("c", SCREENINGS)
def test_oracle_centred_green_function_solves_the_pde(n, c):
    """Centred-pole oracle: -ΔG + cG = 0 off the pole, G(R) = 0, and G' is its derivative."""
    big_r = 1.0

    def g_of(x):
        return float(exact.green_centered(np.linalg.norm(x), big_r, n, c))

    assert float(exact.green_centered(big_r, big_r, n, c)) == pytest.approx(0.0, abs=1e-14)
    for r in (0.25, 0.6):
        x = _point(n, r, seed=3)
        g = float(exact.green_centered(r, big_r, n, c))
        assert -exact.fd_laplacian(g_of, x, h=1e-4) + c * g == pytest.approx(0.0, abs=1e-4)
        dg = exact.green_centered_dr(r, big_r, n, c)
        np.testing.assert_allclose(
            exact.radial_field(x[None], dg)[0], exact.fd_gradient(g_of, x), rtol=1e-7
        )


@pytest.mark.parametrize("n", [2, 3, 5])
def test_oracle_kelvin_green_function_is_harmonic_symmetric_and_zero_on_the_sphere(n):
    """The Kelvin oracle G(x, z) is harmonic in x ≠ z, symmetric, and zero on |x - x_c| = R."""
    center, big_r = np.zeros(n), 1.0
    z = _point(n, 0.4, seed=4)
    on_sphere = big_r * exact.directions_fixed(n, seed=5)
    assert float(exact.kelvin_green(on_sphere, z, center, big_r)) == pytest.approx(0.0, abs=1e-13)
    x = _point(n, 0.7, seed=6)
    assert float(exact.kelvin_green(x, z, center, big_r)) == pytest.approx(
        float(exact.kelvin_green(z, x, center, big_r)), rel=1e-12
    )
    lap = exact.fd_laplacian(lambda p: float(exact.kelvin_green(p, z, center, big_r)), x, h=1e-4)
    assert lap == pytest.approx(0.0, abs=1e-5)


# --------------------------------------------------------------------------- point source in a ball
CENTRED_RADII = [0.25, 0.6, 0.85]  # 0.25: the source lies in the first ball (deterministic term)


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("c", SCREENINGS)
@pytest.mark.parametrize("r", CENTRED_RADII)
def test_point_source_at_ball_centre_matches_centred_green_function(n, c, r):
    """Centred unit source: u = G_B(|x|), ∇u = G_B'(r)·x/|x|; value and gradient are unbiased."""
    big_r = 1.0
    dom = wosmanip.BallDomain(np.zeros(n), big_r)
    x = _point(n, r, seed=10 + n)
    with _heavy_tails_expected(n):
        est = wosmanip.estimate(dom, x, wosmanip.PointSource(np.zeros(n)), _settings(c, seed=1))
    u = float(exact.green_centered(r, big_r, n, c))
    grad = exact.radial_field(x[None], exact.green_centered_dr(r, big_r, n, c))[0]
    bias = 2 * EPS * abs(float(exact.green_centered_dr(big_r, big_r, n, c)))
    check_estimate(
        est,
        u,
        grad,
        k=_k_for_point_source(n),
        bias_u=bias,
        bias_grad=gradient_ratio(est.safe_radius, n, c) * bias,
        what=f"centred source n={n} c={c} r={r}",
    )


def _off_centre_points(n):
    z = _point(n, 0.4, seed=20)
    return z, [
        ("near source (in first ball)", z + 0.15 * exact.directions_fixed(n, seed=21)),
        ("opposite side", -0.5 * z / np.linalg.norm(z) + 0.1 * exact.directions_fixed(n, seed=22)),
        ("near the sphere", 0.9 * exact.directions_fixed(n, seed=23)),
    ]


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("which", [0, 1, 2])
def test_point_source_off_centre_matches_kelvin_green_function(n, which):
    """At c = 0 an off-centre source gives the Kelvin Green function: checks the in-walk term."""
    big_r = 1.0
    dom = wosmanip.BallDomain(np.zeros(n), big_r)
    z, points = _off_centre_points(n)
    label, x = points[which]
    with _heavy_tails_expected(n):
        est = wosmanip.estimate(dom, x, wosmanip.PointSource(z), _settings(0.0, seed=2))
    u = float(exact.kelvin_green(x, z, np.zeros(n), big_r))
    grad = exact.kelvin_green_grad(x, z, np.zeros(n), big_r)
    bias = 2 * EPS * exact.kelvin_boundary_flux(z, np.zeros(n), big_r, n)
    check_estimate(
        est,
        u,
        grad,
        k=_k_for_point_source(n),
        bias_u=bias,
        bias_grad=gradient_ratio(est.safe_radius, n, 0.0) * bias,
        what=f"off-centre source n={n} {label}",
    )


def test_point_source_strength_scales_the_estimate_linearly():
    """strength s gives exactly s times the unit-source estimate (same walks): f = s·δ_z."""
    n = 3
    dom = wosmanip.BallDomain(np.zeros(n), 1.0)
    x = _point(n, 0.3, seed=1)
    s = _settings(1.0, seed=3, n_walks=4096)
    one = wosmanip.estimate(dom, x, wosmanip.PointSource(np.zeros(n)), s)
    three = wosmanip.estimate(dom, x, wosmanip.PointSource(np.zeros(n), strength=3.0), s)
    assert three.value == pytest.approx(3 * one.value, rel=1e-12)
    np.testing.assert_allclose(three.gradient, 3 * one.gradient, rtol=1e-12)


# --------------------------------------------------------------------------- goal ball in annulus
ANNULUS_RADII = [0.4, 0.6, 0.85]
RHO, R_OUT = 0.3, 1.0


def _annulus_cases():
    for n in DIMS:
        for c in SCREENINGS:
            for imp in (False, True):
                if imp and n < 3:
                    continue
                yield n, c, imp


def _check_annulus(est, x, n, c, what, k=4.0):
    r = float(np.linalg.norm(x))
    u, du = exact.annulus(r, RHO, R_OUT, n, c)
    grad = exact.radial_field(x[None], du)[0]
    flux = max(
        abs(float(exact.annulus(RHO, RHO, R_OUT, n, c)[1])),
        abs(float(exact.annulus(R_OUT, RHO, R_OUT, n, c)[1])),
    )
    bias = 2 * EPS * flux
    check_estimate(
        est,
        float(u),
        grad,
        k=k,
        bias_u=bias,
        bias_grad=gradient_ratio(est.safe_radius, n, c) * bias,
        what=what,
    )


@pytest.mark.parametrize(("n", "c", "importance"), list(_annulus_cases()))
@pytest.mark.parametrize("r", ANNULUS_RADII)
def test_goal_ball_in_outer_sphere_matches_radial_annulus_solution(n, c, importance, r):
    """u = 1 on |x| = ρ, 0 on |x| = R: the goal-ball estimator (with or without IS) is unbiased."""
    dom = wosmanip.BallDomain(np.zeros(n), R_OUT)
    goal = wosmanip.GoalBall(np.zeros(n), RHO)
    x = _point(n, r, seed=30 + n)
    est = wosmanip.estimate(dom, x, goal, _settings(c, seed=4, importance=importance))
    _check_annulus(est, x, n, c, f"annulus n={n} c={c} importance={importance} r={r}")


def test_goal_value_scales_the_estimate_linearly():
    """GoalBall(value=v) gives exactly v times the unit-goal estimate (same walks)."""
    n = 3
    dom = wosmanip.BallDomain(np.zeros(n), R_OUT)
    x = _point(n, 0.5, seed=1)
    s = _settings(1.0, seed=5, n_walks=4096)
    one = wosmanip.estimate(dom, x, wosmanip.GoalBall(np.zeros(n), RHO), s)
    half = wosmanip.estimate(dom, x, wosmanip.GoalBall(np.zeros(n), RHO, value=-0.5), s)
    assert half.value == pytest.approx(-0.5 * one.value, rel=1e-12)
    np.testing.assert_allclose(half.gradient, -0.5 * one.gradient, rtol=1e-12)


# --------------------------------------------------------------------------- exterior goal ball
@pytest.mark.parametrize("n", [3, 5])
@pytest.mark.parametrize("c", [0.0, 1.0])
@pytest.mark.parametrize("importance", [False, True])
def test_goal_ball_in_free_space_matches_exterior_solution_with_escape(n, c, importance):
    """Goal ball in free space: u = (ρ/r)^{n-2} or r^{-ν}K_ν(μr)/(ρ^{-ν}K_ν(μρ)); escapes count 0.

    Escape bias: an escaped walk sits at |x| > M + ρ, where u < u(M + ρ); that bound is allowed.
    """
    rho, max_radius = 0.5, 1e4
    dom = wosmanip.SlabDomain(n, 0, -1e7, 1e7)  # never reached before escape: free space
    goal = wosmanip.GoalBall(np.zeros(n), rho)
    s = _settings(c, seed=6, importance=importance, max_radius=max_radius)
    for r in (0.7, 1.5):
        x = _point(n, r, seed=40 + n)
        est = wosmanip.estimate(dom, x, goal, s)
        u, du = exact.exterior_goal(r, rho, n, c)
        grad = exact.radial_field(x[None], du)[0]
        escape = float(exact.exterior_goal(max_radius + rho, rho, n, c)[0])
        bias = escape + 2 * EPS * abs(float(exact.exterior_goal(rho, rho, n, c)[1]))
        check_estimate(
            est,
            float(u),
            grad,
            bias_u=bias,
            bias_grad=gradient_ratio(est.safe_radius, n, c) * bias,
            what=f"exterior n={n} c={c} importance={importance} r={r}",
        )
        if c == 0.0 and not importance:
            assert est.stats.outcomes["escaped"] > 0


# --------------------------------------------------------------------------- reflecting walls
def _wall_point(n, r, x1, seed):
    """Point at distance r from 0 with coordinate x_1 (axis 1, the wall normal) = x1."""
    d = exact.directions_fixed(n, seed=seed).copy()
    d[1] = 0.0
    d /= np.linalg.norm(d)
    p = np.sqrt(r * r - x1 * x1) * d
    p[1] = x1
    return p


def _half_box(n, upper, reflecting=True):
    lo = np.full(n, -np.inf)
    hi = np.full(n, np.inf)
    lo[1], hi[1] = 0.0, upper
    mask = np.zeros(n, dtype=bool)
    mask[1] = True
    return wosmanip.Box(lo, hi, reflecting=mask if reflecting else False)


WALL_POINTS = [(0.5, 0.01), (0.7, 0.1), (0.45, 0.4)]  # (r, x_1): close to, near, far from the wall


def _reflect_annulus_cases():
    for n in DIMS:
        for c in (0.0, 5.0):
            for imp in (False, True):
                if imp and (
                    n < 3 or c == 0.0
                ):  # importance + reflecting at c = 0 warns (heavy tails)
                    continue
                yield n, c, imp


@pytest.mark.parametrize(("n", "c", "importance"), list(_reflect_annulus_cases()))
def test_reflecting_symmetry_plane_reproduces_annulus_solution(n, c, importance):
    """A Neumann wall on the annulus' symmetry plane x_1 = 0 leaves the radial solution as is."""
    dom = wosmanip.BallDomain(np.zeros(n), R_OUT)
    goal = wosmanip.GoalBall(np.zeros(n), RHO)
    box = _half_box(n, upper=R_OUT)
    s = _settings(c, seed=7, importance=importance)
    for r, x1 in WALL_POINTS:
        x = _wall_point(n, r, x1, seed=50 + n)
        est = wosmanip.estimate(dom, x, goal, s, box=box)
        _check_annulus(
            est, x, n, c, f"half annulus n={n} c={c} importance={importance} r={r} x1={x1}"
        )


def _wall_source_points(n):
    z3 = np.array([0.3, 0.2, 0.1])
    pts3 = {
        "far from wall and source": np.array([-0.3, 0.7, 0.0]),
        "near wall, source image in first ball": np.array([0.25, 0.05, 0.05]),
        "mid, no image in first ball": np.array([-0.25, 0.35, -0.2]),
    }

    def emb(v):
        out = np.zeros(n)
        m = min(n, 3)
        out[:m] = v[:m]
        return out

    return emb(z3), {k: emb(v) for k, v in pts3.items()}


@pytest.mark.parametrize("n", [2, 3, 5])
@pytest.mark.parametrize(
    "which",
    [
        "far from wall and source",
        "near wall, source image in first ball",
        "mid, no image in first ball",
    ],
)
def test_reflecting_wall_with_point_source_matches_even_image_green_function(n, which):
    """Neumann wall x_1 = 0, source z, c = 0: u = G(x, z) + G(x, z'), z' the mirror image of z."""
    big_r = 1.0
    dom = wosmanip.BallDomain(np.zeros(n), big_r)
    z, pts = _wall_source_points(n)
    zm = z.copy()
    zm[1] = -zm[1]
    x = pts[which]
    with _heavy_tails_expected(n):
        est = wosmanip.estimate(
            dom, x, wosmanip.PointSource(z), _settings(0.0, seed=8), box=_half_box(n, upper=big_r)
        )
    c0 = np.zeros(n)
    u = float(exact.kelvin_green(x, z, c0, big_r) + exact.kelvin_green(x, zm, c0, big_r))
    grad = exact.kelvin_green_grad(x, z, c0, big_r) + exact.kelvin_green_grad(x, zm, c0, big_r)
    bias = 4 * EPS * exact.kelvin_boundary_flux(z, c0, big_r, n)
    check_estimate(
        est,
        u,
        grad,
        k=_k_for_point_source(n),
        bias_u=bias,
        bias_grad=gradient_ratio(est.safe_radius, n, 0.0) * bias,
        what=f"reflecting wall + source n={n} x={which}",
    )


@pytest.mark.parametrize("n", [2, 3, 5])
@pytest.mark.parametrize(
    "which",
    [
        "far from wall and source",
        "near wall, source image in first ball",
        "mid, no image in first ball",
    ],
)
def test_absorbing_wall_with_point_source_matches_odd_image_green_function(n, which):
    """Absorbing (u = 0) box face x_1 = 0 in the ball, source z: u = G(x, z) - G(x, z') (c = 0)."""
    big_r = 1.0
    dom = wosmanip.BallDomain(np.zeros(n), big_r)
    z, pts = _wall_source_points(n)
    zm = z.copy()
    zm[1] = -zm[1]
    x = pts[which]
    with _heavy_tails_expected(n):
        est = wosmanip.estimate(
            dom,
            x,
            wosmanip.PointSource(z),
            _settings(0.0, seed=9),
            box=_half_box(n, upper=2 * big_r, reflecting=False),
        )
    c0 = np.zeros(n)
    u = float(exact.kelvin_green(x, z, c0, big_r) - exact.kelvin_green(x, zm, c0, big_r))
    grad = exact.kelvin_green_grad(x, z, c0, big_r) - exact.kelvin_green_grad(x, zm, c0, big_r)
    bias = 4 * EPS * exact.kelvin_boundary_flux(z, c0, big_r, n)
    check_estimate(
        est,
        u,
        grad,
        k=_k_for_point_source(n),
        bias_u=bias,
        bias_grad=gradient_ratio(est.safe_radius, n, 0.0) * bias,
        what=f"absorbing wall + source n={n} x={which}",
    )


def test_reflecting_importance_at_zero_screening_warns():
    """Importance sampling + reflecting limits at c = 0 has heavy-tailed weights: it must warn."""
    n = 3
    dom = wosmanip.BallDomain(np.zeros(n), R_OUT)
    x = _wall_point(n, 0.5, 0.1, seed=1)
    with pytest.warns(wosmanip.WosmanipWarning, match="reflecting"):
        wosmanip.estimate(
            dom,
            x,
            wosmanip.GoalBall(np.zeros(n), RHO),
            _settings(0.0, seed=1, importance=True, n_walks=512),
            box=_half_box(n, upper=R_OUT),
        )


# --------------------------------------------------------------------------- 1/√N
@pytest.mark.parametrize(
    ("label", "n", "goal_kind", "c"),
    [
        ("goal ball 3-D", 3, "ball", 1.0),
        ("point source 2-D", 2, "source", 0.0),
        ("goal ball 5-D importance", 5, "ball-is", 1.0),
    ],
)
def test_standard_error_falls_like_one_over_sqrt_n(label, n, goal_kind, c):
    """From N to 16N walks value and gradient SEs shrink by 4 (in [3.2, 4.8]): the SE tracks N."""
    dom = wosmanip.BallDomain(np.zeros(n), 1.0)
    if goal_kind == "source":
        goal = wosmanip.PointSource(0.2 * exact.directions_fixed(n, seed=1))
    else:
        goal = wosmanip.GoalBall(np.zeros(n), RHO)
    x = _point(n, 0.55, seed=2)
    imp = goal_kind == "ball-is"
    small = wosmanip.estimate(dom, x, goal, _settings(c, seed=11, n_walks=4000, importance=imp))
    big = wosmanip.estimate(dom, x, goal, _settings(c, seed=12, n_walks=64000, importance=imp))
    ratios = np.r_[small.value_se / big.value_se, small.gradient_se / big.gradient_se]
    assert np.all((ratios >= 3.2) & (ratios <= 4.8)), f"{label}: SE ratios {ratios}"
