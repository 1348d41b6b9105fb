"""Closed-form ball kernels (wosmanip.green) and the walk loop's Bessel tables vs exact math.

Every check here is deterministic: quadrature, finite differences of exact Green's functions, series
and scipy's Bessel functions. Tolerances are set by the numerics of the check (quadrature ~1e-12,
central differences O(h²) ~1e-9), not by Monte Carlo noise.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import integrate, special

from tests import exact
from wosmanip import green
from wosmanip.walk._tables import _DT, _N_NODES, log_mass, log_mass_table, log_psi, log_psi_table

DIMS = [2, 3, 5, 7]
MU_R = [0.01, 1.0, 30.0]
RADIUS = 1.3


def _screening(mu_r: float, radius: float = RADIUS) -> float:
    return (mu_r / radius) ** 2


def _radial_quad(fn, radius, mu):
    """∫_0^R fn(r) dr with a break point at the screening length, to near machine precision."""
    pts = [p for p in (1.0 / mu if mu > 0 else None, 0.1 * radius) if p is not None and p < radius]
    val, _ = integrate.quad(
        fn, 0.0, radius, points=pts or None, limit=400, epsabs=0.0, epsrel=1e-13
    )
    return val


# --------------------------------------------------------------------------- mass identities
@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("mu_r", [0.0, *MU_R])
def test_green_ball_integral_equals_one_minus_poisson_mass_over_c(n, mu_r):
    """∫_B G_B = (1 - C(R))/c (R²/(2n) at c = 0): ties source term to survival weight."""
    c = _screening(mu_r)
    area = exact.sphere_area(n)

    def integrand(r):
        return area * r ** (n - 1) * float(green.green_ball(r, RADIUS, n, c))

    got = _radial_quad(integrand, RADIUS, np.sqrt(c))
    if c == 0.0:
        want = RADIUS**2 / (2 * n)
    else:
        want = (1.0 - float(green.poisson_kernel_mass(RADIUS, n, c))) / c
    assert got == pytest.approx(want, rel=1e-8)


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("mu_r", [0.0, *MU_R])
def test_gradient_moment_identity_ties_green_gradient_to_gradient_weight(n, mu_r):
    """∫_B ∂_a G_B y_a dy = (1 - R·W(R)/n)/c: ties the gradient kernel to the gradient weight W.

    At c = 0 the right side is R²/(2(n+2)). This is the l = 1 analogue of the mass identity.

    Derivation: w solves (-Δ + c)w = y_a in the fixed ball, w = 0 on the sphere; then
    w = (x_a/c)[1 - r^{-ν-1}I_{ν+1}(μr)/(R^{-ν-1}I_{ν+1}(μR))] and ∂_a w(centre) = (1 - R W(R)/n)/c.
    """
    c = _screening(mu_r)
    area = exact.sphere_area(n)

    def integrand(r):
        off = np.zeros(n)
        off[0] = r
        s = green.green_ball_gradient(off, RADIUS, n, c)[0] / r  # ∇G = (y - x)·s(r)
        return area / n * r ** (n + 1) * s

    got = _radial_quad(integrand, RADIUS, np.sqrt(c))
    if c == 0.0:
        want = RADIUS**2 / (2 * (n + 2))
    else:
        want = (1.0 - RADIUS * float(green.gradient_weight(RADIUS, n, c)) / n) / c
    assert got == pytest.approx(want, rel=1e-8)


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("mu_r", [0.01, 1.0, 30.0, 300.0])
def test_poisson_mass_and_gradient_weight_match_direct_bessel_formulas(n, mu_r):
    """C(R) and W(R) equal their textbook Bessel formulas (unscaled scipy iv, no overflow there)."""
    c = _screening(mu_r)
    nu, z = n / 2 - 1, mu_r
    want_c = (z / 2) ** nu / (special.gamma(nu + 1) * special.iv(nu, z))
    want_w = (n / RADIUS) * (z / 2) ** (nu + 1) / (special.gamma(nu + 2) * special.iv(nu + 1, z))
    assert float(green.poisson_kernel_mass(RADIUS, n, c)) == pytest.approx(want_c, rel=1e-11)
    assert float(green.gradient_weight(RADIUS, n, c)) == pytest.approx(want_w, rel=1e-11)


# --------------------------------------------------------------------------- Laplace limits
@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("radius", [0.1, 1.0, 7.0])
def test_screened_kernels_tend_to_laplace_kernels_as_c_goes_to_zero(n, radius):
    """C → 1, W → n/R and G_B, ∇G_B → their Laplace forms as c → 0: no jump at the c = 0 switch."""
    tiny = 1e-10
    assert float(green.poisson_kernel_mass(radius, n, 0.0)) == 1.0
    assert float(green.gradient_weight(radius, n, 0.0)) == pytest.approx(n / radius, rel=1e-15)
    assert float(green.poisson_kernel_mass(radius, n, tiny)) == pytest.approx(1.0, rel=1e-8)
    assert float(green.gradient_weight(radius, n, tiny)) == pytest.approx(n / radius, rel=1e-8)
    r = radius * np.array([0.01, 0.3, 0.9])
    np.testing.assert_allclose(
        green.green_ball(r, radius, n, tiny), green.green_ball(r, radius, n, 0.0), rtol=1e-8
    )
    off = r[:, None] * exact.directions_fixed(n)[None, :]
    np.testing.assert_allclose(
        green.green_ball_gradient(off, radius, n, tiny),
        green.green_ball_gradient(off, radius, n, 0.0),
        rtol=1e-8,
        atol=0.0,
    )


# --------------------------------------------------------------------------- large μR stability
@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("mu_r", [700.0, 2000.0])
def test_kernels_stay_finite_without_warnings_for_large_mu_r(n, mu_r):
    """At μR = 700 and 2000 no kernel overflows, gives NaN or warns; > 0 where representable."""
    radius = 1.0
    c = mu_r**2
    r = radius * np.array([1e-3, 0.1, 0.35, 0.5, 0.9, 0.999])
    off = r[:, None] * exact.directions_fixed(n)[None, :]
    with warnings.catch_warnings(), np.errstate(all="raise", under="ignore"):
        warnings.simplefilter("error")
        mass = float(green.poisson_kernel_mass(radius, n, c))
        weight = float(green.gradient_weight(radius, n, c))
        g = green.green_ball(r, radius, n, c)
        dg = green.green_ball_gradient(off, radius, n, c)
        phi = green.free_space_green(r, n, c)
    for name, val in (("C", mass), ("W", weight), ("G_B", g), ("grad G_B", dg), ("Phi", phi)):
        assert np.all(np.isfinite(val)), f"{name} not finite at mu*R = {mu_r}: {val}"
    # ln C(R) ≈ ν ln(z/2) - ln Γ(ν+1) - z + ½ ln(2πz): C is representable iff that is > -700.
    nu = n / 2 - 1
    log_c = nu * np.log(mu_r / 2) - special.gammaln(nu + 1) - mu_r + 0.5 * np.log(2 * np.pi * mu_r)
    assert mass >= 0.0 and weight >= 0.0
    if log_c > -700:
        assert mass > 0.0 and weight > 0.0
    # G_B(r) ≈ Φ(r) ~ e^{-μr}: positive wherever μr < 700 (and not within 1% of the sphere).
    assert np.all(g >= 0.0)
    assert np.all(g[(np.sqrt(c) * r < 690) & (r < 0.99 * radius)] > 0.0)
    # ∇_x G_B points from x toward y (positive multiple of the offset) where it is representable.
    radial = np.einsum("ij,ij->i", dg, off)
    assert np.all(radial >= 0.0)
    assert np.all(radial[(np.sqrt(c) * r < 690) & (r < 0.99 * radius)] > 0.0)


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("c", [0.0, 1.0, 25.0])
def test_poisson_mass_decreases_with_radius(n, c):
    """C(R) strictly decreases in R for c > 0 (bigger balls lose more mass); C = 1 at c = 0."""
    radii = np.geomspace(1e-4, 2000.0 / max(np.sqrt(c), 1.0), 400)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mass = green.poisson_kernel_mass(radii, n, c)
    assert np.all(np.isfinite(mass)) and np.all(mass <= 1.0) and np.all(mass >= 0.0)
    if c == 0.0:
        assert np.all(mass == 1.0)
        return
    pos = mass > 0
    d = np.diff(mass[pos])
    assert np.all(d < 0.0), f"C not strictly decreasing: max diff {d.max()}"
    assert np.all(np.diff(mass) <= 0.0)


# --------------------------------------------------------------------------- gradient formula
def _kelvin_cases():
    for n in DIMS:
        for frac in (0.15, 0.5, 0.9):
            yield n, frac


@pytest.mark.parametrize(("n", "frac"), list(_kelvin_cases()))
def test_green_gradient_matches_finite_difference_of_kelvin_green_function(n, frac):
    """At c = 0, ∇_x G_B (ball fixed) equals a finite difference of the Kelvin Green function."""
    rng = np.random.default_rng(100 + n)
    center = rng.uniform(-1, 1, n)
    radius = 1.7
    y = center + frac * radius * exact.directions_fixed(n, seed=n)

    def g_of_x(x):
        # Green's function of the fixed ball with pole y, as a function of x (symmetric in x, y).
        return float(exact.kelvin_green(x, y, center, radius))

    fd = exact.fd_gradient(g_of_x, center, h=1e-5 * radius)
    got = green.green_ball_gradient(y - center, radius)
    np.testing.assert_allclose(got, fd, rtol=1e-7, atol=1e-9 * np.linalg.norm(fd))
    # and the analytic gradient of the oracle agrees with its own finite difference
    np.testing.assert_allclose(
        exact.kelvin_green_grad(center, y, center, radius),
        fd,
        rtol=1e-7,
        atol=1e-9 * np.linalg.norm(fd),
    )


@pytest.mark.parametrize(("n", "frac"), list(_kelvin_cases()))
def test_screened_green_gradient_tends_to_kelvin_value_as_c_goes_to_zero(n, frac):
    """At c = 1e-10 the screened l = 1 formula gives the Kelvin finite difference (c → 0 limit)."""
    rng = np.random.default_rng(100 + n)
    center = rng.uniform(-1, 1, n)
    radius = 1.7
    y = center + frac * radius * exact.directions_fixed(n, seed=n)
    fd = exact.fd_gradient(
        lambda x: float(exact.kelvin_green(x, y, center, radius)), center, h=1e-5 * radius
    )
    got = green.green_ball_gradient(y - center, radius, n, 1e-10)
    np.testing.assert_allclose(got, fd, rtol=1e-6, atol=1e-9 * np.linalg.norm(fd))


def test_legendre_series_oracle_reproduces_free_space_screened_green():
    """Sanity of the 3-D oracle: its free part sums to e^{-μ|x-y|}/(4π|x-y|)."""
    for c in (0.5, 4.0, 30.0):
        mu = np.sqrt(c)
        x = np.array([0.2, -0.1, 0.3])
        y = np.array([-0.4, 0.5, 0.1])
        d = np.linalg.norm(x - y)
        got = exact.screened_free_space_series_3d(x, y, c, l_max=80)
        assert got == pytest.approx(np.exp(-mu * d) / (4 * np.pi * d), rel=1e-12)


@pytest.mark.parametrize("c", [0.5, 4.0, 30.0, 400.0])
@pytest.mark.parametrize("frac", [0.1, 0.5, 0.95])
def test_screened_green_gradient_matches_finite_difference_of_3d_legendre_series(c, frac):
    """For c > 0 in 3-D, ∇_x G_B equals a finite difference of the ball's Legendre series.

    G = (μ/2π²) Σ (2l+1) i_l(μr_<)[k_l(μr_>) - k_l(μR) i_l(μr_>)/i_l(μR)] P_l(cos γ) is built
    from scipy's spherical Bessel functions only, so normalisation, Bessel order and sign of the
    l = 1
    formula are checked independently; its x = centre value (only l = 0 survives) also checks G_B.
    """
    radius = 1.3
    y = frac * radius * exact.directions_fixed(3, seed=7)
    h = 1e-5
    fd = exact.fd_gradient(
        lambda x: exact.screened_ball_green_3d(x, y, radius, c, l_max=20), np.zeros(3), h=h
    )
    got = green.green_ball_gradient(y, radius, 3, c)
    np.testing.assert_allclose(got, fd, rtol=2e-7, atol=1e-10 * np.linalg.norm(fd))
    g0 = exact.screened_ball_green_3d(np.zeros(3), y, radius, c)
    assert float(green.green_ball(np.linalg.norm(y), radius, 3, c)) == pytest.approx(g0, rel=1e-11)


# --------------------------------------------------------------------------- G_B structure
@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("mu_r", [0.0, *MU_R])
def test_green_ball_is_free_space_green_minus_regular_part_and_vanishes_on_sphere(n, mu_r):
    """G_B = Φ(r) - Φ(R)·[(μr)^{-ν}I_ν(μr)]/[(μR)^{-ν}I_ν(μR)] and G_B(R) = 0 (Dirichlet)."""
    c = _screening(mu_r)
    mu, nu = np.sqrt(c), n / 2 - 1
    r = RADIUS * np.array([1e-3, 0.05, 0.3, 0.7, 0.99])
    phi_r = green.free_space_green(r, n, c)
    phi_big = float(green.free_space_green(RADIUS, n, c))
    if c == 0.0:
        ratio = np.ones_like(r)
    else:
        ratio = (
            (r / RADIUS) ** (-nu)
            * special.ive(nu, mu * r)
            / special.ive(nu, mu * RADIUS)
            * np.exp(mu * (r - RADIUS))
        )
    want = phi_r - phi_big * ratio
    got = green.green_ball(r, RADIUS, n, c)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-13 * np.max(np.abs(phi_r)))
    # independent closed form from the test oracles
    np.testing.assert_allclose(got, exact.green_centered(r, RADIUS, n, c), rtol=1e-10)
    assert float(green.green_ball(RADIUS, RADIUS, n, c)) == 0.0
    assert float(green.green_ball(1.5 * RADIUS, RADIUS, n, c)) == 0.0
    # continuity at the sphere: G_B(R(1-δ)) ≈ |G_B'(R)|·Rδ
    delta = 1e-7
    near = float(green.green_ball(RADIUS * (1 - delta), RADIUS, n, c))
    slope = abs(float(exact.green_centered_dr(RADIUS, RADIUS, n, c)))
    assert near == pytest.approx(slope * RADIUS * delta, rel=1e-5, abs=1e-15)


@pytest.mark.parametrize("n", DIMS)
def test_unit_sphere_area_matches_known_values(n):
    """ω_n: 2π, 4π, 8π²/3, 16π³/15 for n = 2, 3, 5, 7 (normalises every kernel)."""
    known = {2: 2 * np.pi, 3: 4 * np.pi, 5: 8 * np.pi**2 / 3, 7: 16 * np.pi**3 / 15}
    assert green.unit_sphere_area(n) == pytest.approx(known[n], rel=1e-14)


# --------------------------------------------------------------------------- walk-loop tables
def _exact_log_mass(nu, z):
    if z < 1e-6:  # series: C = 1/(1 + q/(ν+1) + q²/(2(ν+1)(ν+2)) + …), q = (z/2)²
        q = (z / 2) ** 2
        return -np.log1p(q / (nu + 1) + q * q / (2 * (nu + 1) * (nu + 2)))
    return nu * np.log(z / 2) - special.gammaln(nu + 1) - np.log(special.ive(nu, z)) - z


def _exact_log_psi(nu, z):
    if z == 0.0:
        return special.gammaln(nu) + (nu - 1) * np.log(2.0)
    return nu * np.log(z) + np.log(special.kve(nu, z)) - z


def _table_grid(lo, hi):
    """z points in [lo, hi): log-spaced, uniform, and every interpolation-interval midpoint."""
    mids = np.expm1((np.arange(_N_NODES) + 0.5) * _DT)
    z = np.concatenate(
        [[0.0, 1e-12, 1e-9], np.geomspace(1e-8, 2e4, 6000), mids, np.linspace(0.0, 2e4, 3001)[:-1]]
    )
    z = np.unique(z)
    return z[(z >= lo) & (z < hi)]


_TABLE_RANGES = {"table z<1e4": (0.0, 1e4), "asymptotic 1e4<=z<=2e4": (1e4, 2e4 + 1)}


@pytest.mark.parametrize("zrange", list(_TABLE_RANGES))
@pytest.mark.parametrize("nu", [0.0, 0.5, 1.5, 2.5])
def test_log_mass_table_matches_scipy_to_1e9(nu, zrange):
    """The tabulated per-step survival weight ln C_ν(z) is exact to relative 1e-9 on [0, 2e4]."""
    tab = log_mass_table(nu)
    z = _table_grid(*_TABLE_RANGES[zrange])
    err = np.array([log_mass(tab, zz) - _exact_log_mass(nu, zz) for zz in z])
    worst = int(np.argmax(np.abs(err)))
    # |Δ ln C| is the relative error of C itself
    assert np.abs(err[worst]) <= 1e-9, (
        f"nu={nu}: |Δ ln C| = {abs(err[worst]):.3g} at z = {z[worst]:.6g}"
    )


@pytest.mark.parametrize("zrange", list(_TABLE_RANGES))
@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5])
def test_log_psi_table_matches_scipy_to_1e9(nu, zrange):
    """The tabulated ln[z^ν K_ν(z)] of importance sampling is exact to relative 1e-9 on [0, 2e4]."""
    tab = log_psi_table(nu)
    z = _table_grid(*_TABLE_RANGES[zrange])
    err = np.array([log_psi(tab, zz) - _exact_log_psi(nu, zz) for zz in z])
    worst = int(np.argmax(np.abs(err)))
    assert np.abs(err[worst]) <= 1e-9, (
        f"nu={nu}: |Δ ln ψ| = {abs(err[worst]):.3g} at z = {z[worst]:.6g}"
    )


def test_log_psi_at_nu_zero_is_ln_k0_on_both_sides_of_the_series_switch():
    """n = 2 point sources use ln K_0: a series below z = 1, the table above; both must be exact."""
    tab = log_psi_table(0.0)
    z = np.r_[np.geomspace(1e-8, 0.999, 200), np.geomspace(1.0, 2e4, 400)]
    got = np.array([log_psi(tab, v) for v in z])
    exact = np.log(special.kve(0.0, z)) - z
    err = np.abs(got - exact) / np.maximum(1.0, np.abs(exact))
    assert err.max() <= 1e-9, f"max error {err.max():.3g} at z = {z[err.argmax()]:.4g}"
    with pytest.raises(ValueError, match="nu"):
        log_psi_table(-0.5)
