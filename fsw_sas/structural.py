"""The paper's last sentence built: designs with the wing-tip bending rate Z_T_dot in the cost.

For each surface set (Table 5's canard, flaperon, both) and each weight w on Z_T_dot^2 (and
optionally on Z_T^2) in J (fsw_sas.synthesis), the design at the design velocity is measured
by the trade figures (every loop continuous unless said, the output-feedback law of the
design through its six outputs, which at the design point equals state feedback):

- ``bending_damping``: damping ratio of the closed-loop root whose eigenvector is most
  bending (fsw_sas.eigen.group_shares; 1 once that root is real);
- ``rms``: stationary RMS of each surface (rad) under the paper's stick noise (variance
  STICK_VARIANCE (rad/s)^2, the fitted tau_n; fsw_sas.rms), batched Lyapunov solves;
- ``gust_q_peak`` (rad/s), ``gust_z_t_peak`` (1): peaks of |q| and |Z_T| over 3 s after the
  sharp SHARP_GUST_FT_S gust (the free response from alpha(0) = gust / V, as
  fsw_sas.responses.sharp_gust_response);
- ``boundary_up`` / ``boundary_up_sampled``: the first instability above the design velocity
  with the gains fixed (fsw_sas.flutter), continuous and the graph's sampled loop at dt;
- ``margins`` / ``margins_sampled``: fsw_sas.margins at the design point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from fsw_plant.paper import DESIGN_VELOCITY, SHARP_GUST_FT_S, STICK_VARIANCE
from fsw_plant.parameters import load_parameters
from fsw_sas.cases import CASES, DesignCase, LoopArrays, arrays_margins, loop_arrays
from fsw_sas.eigen import group_shares
from fsw_sas.flutter import Boundary, case_boundaries
from fsw_sas.margins import Margins
from fsw_sas.riccati import lyapunov_batch

#: Weights on Z_T_dot^2 ((rad/s)^2 per (1/s)^2) of the trade curves: 0, then log-spaced.
DEFAULT_WEIGHTS = np.concatenate([[0.0], np.logspace(-3.0, 2.0, 16)])
#: Surface sets of the family (Table 5's designs).
FAMILY = ("canard", "flaperon", "both")
#: The recommended structural-mode design: the flaperon alone with this Z_T_dot weight. At
#: 1000 ft/s it doubles the bending damping of Table 5's flaperon design with less surface
#: activity, a smaller Z_T gust peak and the same q peak, and keeps 6 dB / 45 deg in the
#: graph's sampled loop (docs/margins.md has the trade curves behind the choice).
RECOMMENDED = ("flaperon", 0.2)
#: Gust response horizon and step, s.
GUST_HORIZON_S = 3.0
GUST_STEP_S = 0.002


@dataclass(frozen=True)
class TradePoint:
    """The trade figures of one design (see the module doc); ``rms`` by surface, rad."""

    case: DesignCase
    z_t_dot_weight: float
    z_t_weight: float
    bending_root: complex
    bending_damping: float
    eigenvalues: np.ndarray
    rms: dict[str, float]
    gust_q_peak: float
    gust_z_t_peak: float
    boundary_up: Boundary
    boundary_up_sampled: Boundary
    margins: Margins
    margins_sampled: Margins
    G_x: np.ndarray


def stacked(arrays: list[LoopArrays]) -> LoopArrays:
    """One LoopArrays of several (same surfaces and outputs), stacked on the first axis."""
    first = arrays[0]
    fields = {name: np.concatenate([getattr(a, name) for a in arrays])
              for name in ("velocities", "A", "B", "C", "D", "B_gust", "D_gust", "G_y",
                           "G_thetac", "D_m")}
    return LoopArrays(case=first.case, **fields)


def bending_roots(A_cl: np.ndarray, states: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(root, damping ratio) of the most bending-dominated root of each stacked A_cl."""
    lam, vec = np.linalg.eig(A_cl)
    share = group_shares(vec, states)["bending"]
    i = np.argmax(share, axis=-1)
    root = np.take_along_axis(lam, i[:, None], axis=1)[:, 0]
    return root, -root.real / np.abs(root)


def stick_rms(arrays: LoopArrays, tau_n: float | None = None,
              variance: float = STICK_VARIANCE) -> np.ndarray:
    """Stationary RMS (N, m) of the surfaces (rad) of the continuous loops under the stick.

    The stick theta_c (tau_n s, stationary variance ``variance`` (rad/s)^2, white-noise
    intensity 2 V / tau_n) is appended to the closed loop, as fsw_sas.rms does, and all
    Lyapunov equations are solved at once.
    """
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    eye = np.eye(arrays.B.shape[-1])
    loop = eye - arrays.G_y @ arrays.D
    K_x = np.linalg.solve(loop, arrays.G_y @ arrays.C)
    K_c = np.linalg.solve(loop, arrays.G_thetac[..., None])[..., 0]
    N, n, _ = arrays.B.shape
    A_a = np.zeros((N, n + 1, n + 1))
    A_a[:, :n, :n] = arrays.A + arrays.B @ K_x
    A_a[:, :n, n] = (arrays.B @ K_c[..., None])[..., 0]
    A_a[:, n, n] = -1.0 / tau_n
    W = np.zeros((N, n + 1, n + 1))
    W[:, n, n] = 2.0 * variance / tau_n
    # A_a P + P A_a^T + W = 0 is lyapunov_batch's equation for A_a^T.
    P = lyapunov_batch(np.swapaxes(A_a, 1, 2), W)
    C_u = np.concatenate([K_x, K_c[..., None]], axis=-1)
    return np.sqrt(np.maximum(np.einsum("nij,njk,nik->ni", C_u, P, C_u), 0.0))


def gust_peaks(arrays: LoopArrays, amplitude: float = SHARP_GUST_FT_S,
               horizon: float = GUST_HORIZON_S, step: float = GUST_STEP_S
               ) -> tuple[np.ndarray, np.ndarray]:
    """Peaks of |q| (rad/s) and |Z_T| (1) of the free responses from alpha(0) = gust / V."""
    states = arrays.case.plant_states
    A_cl = arrays.closed_loop
    x = np.zeros(A_cl.shape[:2])
    x[:, states.index("alpha")] = amplitude / arrays.velocities
    phi = scipy.linalg.expm(A_cl * step)
    iq, iz = states.index("q"), states.index("Z_T")
    q_peak, z_peak = np.abs(x[:, iq]), np.abs(x[:, iz])
    for _ in range(round(horizon / step)):
        x = np.einsum("nij,nj->ni", phi, x)
        q_peak = np.maximum(q_peak, np.abs(x[:, iq]))
        z_peak = np.maximum(z_peak, np.abs(x[:, iz]))
    return q_peak, z_peak


def trade_family(surfaces: str, weights=DEFAULT_WEIGHTS, *, z_t_weight: float = 0.0,
                 design_velocity: float = DESIGN_VELOCITY, dt: float = 1e-3) -> list[TradePoint]:
    """The trade figures of the ``surfaces`` family ('canard', 'flaperon', 'both') over the
    Z_T_dot ``weights`` at ``design_velocity`` ft/s (sampled figures at ``dt`` s)."""
    if surfaces not in FAMILY:
        raise ValueError(f"surfaces must be one of {FAMILY}, got {surfaces!r}")
    cases = [CASES[surfaces].weighted(float(w), z_t_weight) for w in weights]
    arrays = stacked([loop_arrays(c, [design_velocity], design_velocity) for c in cases])
    root, zeta = bending_roots(arrays.closed_loop, arrays.case.plant_states)
    lam = np.linalg.eigvals(arrays.closed_loop)
    zeta = np.where(np.abs(root.imag) < 1e-9 * np.abs(root), 1.0, zeta)
    rms = stick_rms(arrays)
    q_peak, z_peak = gust_peaks(arrays)
    cont = arrays_margins(arrays)
    samp = arrays_margins(arrays, dt=dt)
    out = []
    for k, case in enumerate(cases):
        up = case_boundaries(case, design_velocity)[0]
        up_s = case_boundaries(case, design_velocity, dt=dt)[0]
        out.append(TradePoint(
            case=case, z_t_dot_weight=case.z_t_dot_weight, z_t_weight=case.z_t_weight,
            bending_root=complex(root[k]), bending_damping=float(zeta[k]), eigenvalues=lam[k],
            rms=dict(zip(case.surfaces, map(float, rms[k]), strict=True)),
            gust_q_peak=float(q_peak[k]), gust_z_t_peak=float(z_peak[k]), boundary_up=up,
            boundary_up_sampled=up_s, margins=_pick(cont, k), margins_sampled=_pick(samp, k),
            G_x=arrays.state_gains[k]))
    return out


def _pick(margins: Margins, k: int) -> Margins:
    """The k-th loop of stacked margins, keeping the leading axis (length 1)."""
    values = {name: getattr(margins, name)[k:k + 1] for name in margins.__dataclass_fields__
              if name != "surfaces"}
    return Margins(surfaces=margins.surfaces, **values)


def weight_for_damping(surfaces: str, target: float, *, lo: float = 1e-4, hi: float = 1e2,
                       design_velocity: float = DESIGN_VELOCITY) -> float:
    """Smallest Z_T_dot weight whose design has bending damping ratio >= ``target`` (bisection
    in log w; assumes the damping grows with the weight on [lo, hi], as it does here)."""
    def zeta(w: float) -> float:
        arrays = loop_arrays(CASES[surfaces].weighted(w), [design_velocity], design_velocity)
        root, z = bending_roots(arrays.closed_loop, arrays.case.plant_states)
        return 1.0 if abs(root[0].imag) < 1e-9 * abs(root[0]) else float(z[0])

    if zeta(hi) < target:
        raise ValueError(f"no weight up to {hi:g} gives bending damping {target:g}")
    a, b = math.log(lo), math.log(hi)
    for _ in range(40):
        mid = 0.5 * (a + b)
        a, b = (a, mid) if zeta(math.exp(mid)) >= target else (mid, b)
    return math.exp(b)
