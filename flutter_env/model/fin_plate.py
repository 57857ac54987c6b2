"""Parametric trapezoidal plate fin by Rayleigh–Ritz (paper Section 3.1, Fig. 4a).

The paper's fin data (Table 2, ZONA7/FE modes) are not available, so this module builds
a branch-mode :class:`~flutter_env.model.fin.FinStructure` from a uniform flat plate.

Geometry (SI units, metres)
    ``x`` chordwise, positive downstream, from the root leading edge; ``y`` spanwise from
    the root, ``0 <= y <= span``. Leading edge ``x_le(y) = sweep·y/span``, local chord
    ``c(y) = root_chord + (tip_chord - root_chord)·y/span``. The actuator shaft is the
    spanwise line ``x = axis_x``.

Branch 1 — elastic modes (shaft rotation held, plate clamped along its root chord)
    Kirchhoff plate of uniform thickness ``t``, bending stiffness
    ``D = E t³ / (12 (1 - ν²))`` [N·m]. Trial functions span
    ``w = (y/span)² (x/root_chord)^i (y/span)^j``, ``i + j <= poly_order``, which satisfy
    ``w = ∂w/∂y = 0`` at ``y = 0``. (Internally the same polynomial space is spanned by
    ``η² P_i(s_x) P_j(s_y)`` with Legendre polynomials ``P`` on the planform's bounding box:
    identical Ritz results, much better conditioned mass matrices.)

        U = D/2 ∬ [(w_xx + w_yy)² - 2(1-ν)(w_xx w_yy - w_xy²)] dA     (strain energy)
        T = ρ t/2 ∬ ẇ² dA                                               (kinetic energy)

    The integrals are evaluated with a tensor Gauss–Legendre rule mapped from the unit
    square, ``x = x_le(y) + c(y)·u``, ``y = span·v``, ``dA = span·c(y) du dv``; the rule has
    at least ``poly_order + 3`` points per direction, so it is exact for every integrand.
    ``K φ = ω² M φ`` is solved with :func:`scipy.linalg.eigh`; the first ``n_modes`` are
    kept, mass-normalised (``M_qq = I``) and sign-fixed (displacement at the tip leading
    edge positive; if that is ~0, the largest tip displacement positive).

Branch 2 — rigid rotation about the shaft
    ``w_δ = -(x - axis_x)`` [m/rad] (nose-up ``δ`` positive), ``∂w_δ/∂x = -1``.
    ``M_qδ,i = ρ t ∬ φ_i w_δ dA`` [kg·m/rad], ``M_δδ,plate = ρ t ∬ (x - axis_x)² dA``
    [kg·m²]. The shaft inertia is forced to ``pitch_inertia`` by a rigid hub inertia
    ``J_hub = pitch_inertia - M_δδ,plate`` lumped on the axis (it does not couple with the
    elastic modes); ``J_hub < 0`` is a :class:`ParameterError`.

    ``M = [[I, M_qδ], [M_qδᵀ, pitch_inertia]]``, ``K = diag(ω_i², 0)``,
    ``C = diag(2 ζ ω_i, 0)`` (mass-normalised modes, ``ζ = modal_damping``).

Aerodynamic sampling
    ``FinStructure.points`` is a ``quad_points × quad_points`` Gauss grid on the planform,
    ``weights`` the area elements [m²], ``shapes``/``slopes`` the ``w`` and ``∂w/∂x`` of each
    coordinate (elastic modes first, ``delta`` last). ``half_chord`` is half the mean
    aerodynamic chord, ``b = MAC/2`` with ``MAC = (2/3)·c_r·(1 + λ + λ²)/(1 + λ)``,
    ``λ = tip_chord/root_chord`` (the usual reference length of a tapered surface).
    ``half_thickness_slope`` is ``dh/dx`` of a biconvex section of half thickness
    ``h(ξ) = 2 τ c ξ (1 - ξ)``, ``ξ = (x - x_le)/c``, i.e. ``dh/dx = 2 τ (1 - 2ξ)``
    (``τ = thickness_ratio`` = maximum thickness / chord); only third-order piston theory
    uses it, the structure is always the flat plate of thickness ``t``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np
import scipy.linalg

from flutter_env.errors import (
    ParameterError,
    check_finite,
    check_positive,
    check_range,
)
from flutter_env.model._fields import param
from flutter_env.model.fin import FinStructure

__all__ = ["PlateFinParams", "build_plate_fin", "plate_pitch_inertia", "mean_aerodynamic_chord"]

_PREFIX = "fin"
_MAX_POLY_ORDER = 20
_MAX_QUAD_POINTS = 64


def _check_int(name: str, value: object, lo: int, hi: int) -> int:
    """Return ``value`` as int, or raise unless it is an integer in ``[lo, hi]``."""
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}] (got {value!r})")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}] (got {value!r})") from None
    if not math.isfinite(v) or v != int(v) or not lo <= int(v) <= hi:
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}] (got {value!r})")
    return int(v)


def _n_basis(poly_order: int) -> int:
    """Number of Ritz trial functions ``(p + 1)(p + 2)/2`` for order ``p``."""
    return (poly_order + 1) * (poly_order + 2) // 2


@dataclass(frozen=True)
class PlateFinParams:
    """Parameters of the trapezoidal plate fin (SI units). Validated on construction."""

    root_chord: float = param(
        0.40,
        "m",
        "chord at the root (y = 0)",
        "chosen: missile-fin proportions, scale 0.9 (scripts/calibrate.py)",
    )
    tip_chord: float = param(0.20, "m", "chord at the tip (y = span)", "chosen: taper ratio 0.5")
    span: float = param(0.30, "m", "root-to-tip span", "chosen: 0.75 root chord")
    sweep: float = param(
        0.10,
        "m",
        "x-offset of the tip leading edge from the root leading edge",
        "chosen: a quarter of the root chord",
    )
    thickness: float = param(0.008, "m", "uniform plate thickness", "calibrated: scripts/calibrate.py")
    youngs_modulus: float = param(71e9, "Pa", "Young's modulus", "chosen: aluminium alloy")
    poisson: float = param(0.33, "-", "Poisson's ratio, [0, 0.5)", "chosen: aluminium alloy")
    density: float = param(2800.0, "kg/m^3", "material density", "chosen: aluminium alloy")
    axis_x: float = param(
        0.15,
        "m",
        "shaft axis position from the root leading edge, within the root chord",
        "calibrated: scripts/calibrate.py",
    )
    pitch_inertia: float = param(
        0.0105,
        "kg m^2",
        "target moment of inertia about the shaft (plate + hub)",
        "paper Section 2: 0.0105 kg·m²",
    )
    n_modes: int = param(
        2, "-", "number of elastic branch modes r", "paper Table 2: first two elastic modes of branch 1"
    )
    modal_damping: float = param(
        0.02,
        "-",
        "viscous damping ratio of each elastic mode",
        "chosen: 2 % structural damping of a bolted aluminium fin",
    )
    poly_order: int = param(
        7,
        "-",
        "Rayleigh-Ritz polynomial order",
        "chosen: frequencies converged to < 0.1 % (tests/model/test_fin_plate.py)",
    )
    thickness_ratio: float = param(
        0.03,
        "-",
        "max thickness/chord of the biconvex section (piston theory only)",
        "chosen: 3 % biconvex section (aero.theory = piston3 only)",
    )
    quad_points: int = param(
        16, "-", "Gauss points per direction on the planform", "chosen: aerodynamic integrals converged"
    )

    def __post_init__(self) -> None:
        p = _PREFIX
        s = object.__setattr__
        s(self, "root_chord", check_positive(f"{p}.root_chord", self.root_chord))
        s(self, "tip_chord", check_positive(f"{p}.tip_chord", self.tip_chord))
        s(self, "span", check_positive(f"{p}.span", self.span))
        s(self, "sweep", check_finite(f"{p}.sweep", self.sweep))
        s(self, "thickness", check_positive(f"{p}.thickness", self.thickness))
        s(self, "youngs_modulus", check_positive(f"{p}.youngs_modulus", self.youngs_modulus))
        s(self, "poisson", check_range(f"{p}.poisson", self.poisson, 0.0, 0.5, hi_open=True))
        s(self, "density", check_positive(f"{p}.density", self.density))
        s(self, "axis_x", check_range(f"{p}.axis_x", self.axis_x, 0.0, self.root_chord))
        s(self, "pitch_inertia", check_positive(f"{p}.pitch_inertia", self.pitch_inertia))
        s(
            self,
            "modal_damping",
            check_range(f"{p}.modal_damping", self.modal_damping, 0.0, 1.0, hi_open=True),
        )
        s(self, "poly_order", _check_int(f"{p}.poly_order", self.poly_order, 1, _MAX_POLY_ORDER))
        nb = _n_basis(self.poly_order)
        s(self, "n_modes", _check_int(f"{p}.n_modes", self.n_modes, 1, nb))
        s(
            self,
            "thickness_ratio",
            check_range(f"{p}.thickness_ratio", self.thickness_ratio, 0.0, 0.5, hi_open=True),
        )
        s(self, "quad_points", _check_int(f"{p}.quad_points", self.quad_points, 2, _MAX_QUAD_POINTS))

    @property
    def bending_stiffness(self) -> float:
        """Plate bending stiffness ``D = E t³ / (12 (1 - ν²))`` [N·m]."""
        return self.youngs_modulus * self.thickness**3 / (12.0 * (1.0 - self.poisson**2))

    @property
    def areal_density(self) -> float:
        """Mass per unit area ``ρ t`` [kg/m²]."""
        return self.density * self.thickness

    @property
    def area(self) -> float:
        """Planform area [m²]."""
        return 0.5 * (self.root_chord + self.tip_chord) * self.span

    @classmethod
    def field_docs(cls) -> dict[str, tuple[str, str]]:
        """``{name: (unit, doc)}`` for every field."""
        return {f.name: (f.metadata["unit"], f.metadata["doc"]) for f in fields(cls)}


def mean_aerodynamic_chord(p: PlateFinParams) -> float:
    """Mean aerodynamic chord of the trapezoid ``(2/3) c_r (1 + λ + λ²)/(1 + λ)`` [m]."""
    lam = p.tip_chord / p.root_chord
    return (2.0 / 3.0) * p.root_chord * (1.0 + lam + lam * lam) / (1.0 + lam)


def _cube_integral(a0: float, a1: float, length: float) -> float:
    """``∫_0^L a(y)³ dy`` for ``a`` linear from ``a0`` to ``a1``."""
    return length * (a0**3 + a0**2 * a1 + a0 * a1**2 + a1**3) / 4.0


def plate_pitch_inertia(p: PlateFinParams) -> float:
    """Closed-form inertia of the bare plate about the shaft ``ρ t ∬ (x - axis_x)² dA`` [kg·m²].

    Does not raise when it exceeds ``pitch_inertia`` (useful for calibration scripts).
    """
    te0 = p.root_chord - p.axis_x
    te1 = p.sweep + p.tip_chord - p.axis_x
    le0 = -p.axis_x
    le1 = p.sweep - p.axis_x
    second = (_cube_integral(te0, te1, p.span) - _cube_integral(le0, le1, p.span)) / 3.0
    return p.areal_density * second


@lru_cache(maxsize=64)
def _gauss01(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on ``[0, 1]`` (read-only, cached)."""
    s, w = np.polynomial.legendre.leggauss(n)
    u = 0.5 * (s + 1.0)
    w = 0.5 * w
    u.flags.writeable = False
    w.flags.writeable = False
    return u, w


def _planform_grid(p: PlateFinParams, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tensor Gauss grid on the trapezoid: ``x``, ``y``, area weights, each ``(n*n,)``.

    Ordering: spanwise station outer, chordwise inner.
    """
    u, wu = _gauss01(n)
    v, wv = _gauss01(n)
    chord = p.root_chord + (p.tip_chord - p.root_chord) * v  # (n,)
    x_le = p.sweep * v
    x = (x_le[:, None] + chord[:, None] * u[None, :]).ravel()
    y = np.repeat(p.span * v, n)
    w = (wv[:, None] * p.span * chord[:, None] * wu[None, :]).ravel()
    return x, y, w


def _legendre(s: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Legendre ``P_k(s)``, ``P_k'(s)``, ``P_k''(s)`` for ``k = 0..order``; each ``(order+1, len(s))``."""
    P = np.empty((order + 1, s.size))
    dP = np.zeros_like(P)
    ddP = np.zeros_like(P)
    P[0] = 1.0
    if order >= 1:
        P[1] = s
        dP[1] = 1.0
    for k in range(1, order):
        P[k + 1] = ((2 * k + 1) * s * P[k] - k * P[k - 1]) / (k + 1)
        dP[k + 1] = dP[k - 1] + (2 * k + 1) * P[k]
        ddP[k + 1] = ddP[k - 1] + (2 * k + 1) * dP[k]
    return P, dP, ddP


@lru_cache(maxsize=64)
def _index_pairs(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponent pairs ``(i, j)``, ``i + j <= order``, of the Ritz basis."""
    ii, jj = zip(*[(i, j) for i in range(order + 1) for j in range(order + 1 - i)], strict=True)
    a, b = np.array(ii), np.array(jj)
    a.flags.writeable = False
    b.flags.writeable = False
    return a, b


def _bounding_box(p: PlateFinParams) -> tuple[float, float]:
    """Chordwise extent ``(x_min, x_max)`` of the planform [m]."""
    return min(0.0, p.sweep), max(p.root_chord, p.sweep + p.tip_chord)


def _basis(p: PlateFinParams, x: np.ndarray, y: np.ndarray, second: bool) -> dict[str, np.ndarray]:
    """Trial functions and derivatives at points; each array is ``(n_basis, len(x))``.

    Keys: ``w``, ``wx`` and, if ``second``, ``wxx``, ``wyy``, ``wxy``.
    """
    order = p.poly_order
    x0, x1 = _bounding_box(p)
    hx = 2.0 / (x1 - x0)
    sx = hx * (x - x0) - 1.0
    eta = y / p.span
    sy = 2.0 * eta - 1.0
    Px, dPx, ddPx = _legendre(sx, order)
    Py, dPy, ddPy = _legendre(sy, order)
    # g_j(η) = η² P_j(2η - 1) and its η-derivatives
    g = eta**2 * Py
    ii, jj = _index_pairs(order)
    out = {"w": Px[ii] * g[jj], "wx": hx * dPx[ii] * g[jj]}
    if second:
        g1 = 2.0 * eta * Py + 2.0 * eta**2 * dPy
        g2 = 2.0 * Py + 8.0 * eta * dPy + 4.0 * eta**2 * ddPy
        L = p.span
        out["wxx"] = hx * hx * ddPx[ii] * g[jj]
        out["wyy"] = Px[ii] * g2[jj] / (L * L)
        out["wxy"] = hx * dPx[ii] * g1[jj] / L
    return out


def _ritz_matrices(
    p: PlateFinParams, x: np.ndarray, y: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Ritz stiffness and mass matrices (``n_basis`` square) and the basis at the points."""
    b = _basis(p, x, y, second=True)
    D = p.bending_stiffness
    nu = p.poisson
    wxx_w = b["wxx"] * w
    wyy_w = b["wyy"] * w
    K = D * (
        wxx_w @ b["wxx"].T
        + wyy_w @ b["wyy"].T
        + nu * (wxx_w @ b["wyy"].T + wyy_w @ b["wxx"].T)
        + 2.0 * (1.0 - nu) * (b["wxy"] * w) @ b["wxy"].T
    )
    M = p.areal_density * ((b["w"] * w) @ b["w"].T)
    return 0.5 * (K + K.T), 0.5 * (M + M.T), b


def _sign_fix(p: PlateFinParams, vecs: np.ndarray) -> np.ndarray:
    """Flip each Ritz eigenvector so that its tip-leading-edge displacement is positive.

    When that displacement is negligible (< 1e-6 of the largest tip displacement) the
    largest displacement along the tip chord decides instead.
    """
    xt = p.sweep + p.tip_chord * np.linspace(0.0, 1.0, 11)
    yt = np.full_like(xt, p.span)
    tip = _basis(p, xt, yt, second=False)["w"].T @ vecs  # (11, r), first row = leading edge
    signs = np.empty(vecs.shape[1])
    for k in range(vecs.shape[1]):
        col = tip[:, k]
        big = np.max(np.abs(col))
        ref = col[0] if abs(col[0]) > 1e-6 * big else col[int(np.argmax(np.abs(col)))]
        signs[k] = 1.0 if ref >= 0 else -1.0
    return vecs * signs


def build_plate_fin(p: PlateFinParams) -> FinStructure:
    """Branch-mode :class:`FinStructure` of the trapezoidal plate fin (see module docstring).

    Raises:
        ParameterError: ``fin.pitch_inertia`` smaller than the bare plate's own inertia
            about the shaft, or an ill-posed Ritz problem.
    """
    r = p.n_modes
    n_rr = max(p.quad_points, p.poly_order + 3)
    xr, yr, wr = _planform_grid(p, n_rr)
    Kr, Mr, br = _ritz_matrices(p, xr, yr, wr)
    try:
        lam, vecs = scipy.linalg.eigh(Kr, Mr, subset_by_index=[0, r - 1])
    except np.linalg.LinAlgError as exc:
        raise ParameterError(f"fin.poly_order {p.poly_order}: Ritz eigenproblem failed ({exc})") from None
    vecs = _sign_fix(p, vecs)
    omega = np.sqrt(np.clip(lam, 0.0, None))

    rho_t = p.areal_density
    w_delta_r = -(xr - p.axis_x)
    phi_r = br["w"].T @ vecs  # (P_rr, r)
    m_qd = rho_t * (wr * w_delta_r) @ phi_r
    m_dd_plate = rho_t * float(np.sum(wr * w_delta_r**2))
    j_hub = p.pitch_inertia - m_dd_plate
    if j_hub < 0.0:
        raise ParameterError(
            f"fin.pitch_inertia must be >= the bare plate's inertia about the shaft "
            f"{m_dd_plate:.6g} kg·m² (got {p.pitch_inertia:g}); reduce the plate's thickness, "
            f"density or size, move fin.axis_x, or raise fin.pitch_inertia"
        )

    n = r + 1
    mass = np.eye(n)
    mass[:r, r] = m_qd
    mass[r, :r] = m_qd
    mass[r, r] = p.pitch_inertia
    stiffness = np.zeros((n, n))
    stiffness[np.arange(r), np.arange(r)] = omega**2
    damping = np.zeros((n, n))
    damping[np.arange(r), np.arange(r)] = 2.0 * p.modal_damping * omega

    # aerodynamic sampling grid
    if p.quad_points == n_rr:
        xa, ya, wa, ba = xr, yr, wr, br
    else:
        xa, ya, wa = _planform_grid(p, p.quad_points)
        ba = _basis(p, xa, ya, second=False)
    shapes = np.empty((xa.size, n))
    slopes = np.empty((xa.size, n))
    shapes[:, :r] = ba["w"].T @ vecs
    slopes[:, :r] = ba["wx"].T @ vecs
    shapes[:, r] = -(xa - p.axis_x)
    slopes[:, r] = -1.0
    chord = p.root_chord + (p.tip_chord - p.root_chord) * ya / p.span
    xi = (xa - p.sweep * ya / p.span) / chord
    h_slope = 2.0 * p.thickness_ratio * (1.0 - 2.0 * xi)

    return FinStructure(
        mass=mass,
        stiffness=stiffness,
        damping=damping,
        points=np.column_stack([xa, ya]),
        weights=wa.copy(),
        shapes=shapes,
        slopes=slopes,
        half_chord=0.5 * mean_aerodynamic_chord(p),
        half_thickness_slope=h_slope,
        names=tuple(f"q{i + 1}" for i in range(r)) + ("delta",),
        frequencies_hz=tuple(float(w) / (2.0 * math.pi) for w in omega),
    )
