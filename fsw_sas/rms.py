"""Stationary RMS activity of a closed loop driven by the pilot's stick noise (Table 6).

The commanded pitch rate theta_c is the stick Gauss-Markov state
d(theta_c)/dt = -theta_c / tau_n + v, with v white noise of intensity W = 2 V / tau_n so that
theta_c has the stationary variance V ((rad/s)^2; the paper's V = 0.061). Appending theta_c
to the closed loop's state gives x_a = (x, theta_c) with

    A_a = [[A_cl, b_c], [0, -1/tau_n]],   G = (0, ..., 0, 1)^T,

and the stationary covariance P solves A_a P + P A_a^T + G W G^T = 0. The RMS of an output
y = C_a x_a (C_a = [C_cl, d_c]) is sqrt(diag(C_a P C_a^T)).

``sampled_stick_rms`` is the same for the sampled-data loop of the node graph
(fsw_plant.sampled_plant and fsw_sas.control_law: y_k = C x_k + D u_{k-1},
u_k = K_y y_k + K_u u_{k-1} + K_c theta_c,k, x_{k+1} = Ad x_k + Bu u_k) with the exactly
sampled stick theta_c,k+1 = a theta_c,k + e_k, a = exp(-dt/tau_n), var(e) = V (1 - a^2):
on z_k = (x_k, u_{k-1}, theta_c,k) the loop is z_{k+1} = F z_k + g e_k and the stationary
covariance solves P = F P F^T + g g^T var(e).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from fsw_plant.paper import STICK_VARIANCE
from fsw_plant.parameters import load_parameters
from fsw_sas.control_law import ControlLaw
from fsw_sas.synthesis import STICK_STATE

if TYPE_CHECKING:
    import control


def stick_augmented(A: np.ndarray, b_stick: np.ndarray, C: np.ndarray, d_stick: np.ndarray,
                    tau_n: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_a, G, C_a) of the loop with the stick state appended (see the module doc).

    A (n, n) closed-loop matrix, b_stick (n,) its theta_c input column, C (p, n) and
    d_stick (p,) the outputs' state and theta_c feedthrough. G has shape (n + 1, 1).
    """
    if not np.isfinite(tau_n) or tau_n <= 0.0:
        raise ValueError(f"tau_n must be positive and finite (s), got {tau_n!r}")
    n = A.shape[0]
    A_a = np.zeros((n + 1, n + 1))
    A_a[:n, :n] = A
    A_a[:n, n] = b_stick
    A_a[n, n] = -1.0 / tau_n
    G = np.zeros((n + 1, 1))
    G[n, 0] = 1.0
    return A_a, G, np.hstack([C, np.asarray(d_stick)[:, None]])


def stationary_covariance(A: np.ndarray, G: np.ndarray, W: float) -> np.ndarray:
    """P solving A P + P A^T + G W G^T = 0 (A stable); raises ValueError if A is not."""
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        raise ValueError("the loop is not stable: no stationary covariance")
    P = scipy.linalg.solve_continuous_lyapunov(A, -W * (G @ G.T))
    return 0.5 * (P + P.T)


def rms_activity(loop: control.StateSpace, *, tau_n: float | None = None,
                 variance: float = STICK_VARIANCE) -> dict[str, float]:
    """Stationary RMS of every output of ``loop`` under the stick noise, by output name.

    ``tau_n`` (s) None: the fitted stick time constant; ``variance`` (rad/s)^2: the paper's V.

    ``loop`` is a closed loop from fsw_sas.implementation (inputs (theta_c, gust); outputs
    the plant's outputs then the surfaces), so the result holds e.g. 'canard' in rad, 'q' in
    rad/s, 'n_z' in g, plus 'theta_c' itself (sqrt(variance), rad/s). The gust is off.
    """
    if not np.isfinite(variance) or variance < 0.0:
        raise ValueError(f"variance must be finite and >= 0 (rad/s)^2, got {variance!r}")
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    i = loop.input_labels.index(STICK_STATE)
    A_a, G, C_a = stick_augmented(loop.A, loop.B[:, i], loop.C, loop.D[:, i], tau_n)
    P = stationary_covariance(A_a, G, 2.0 * variance / tau_n)
    names = [*loop.output_labels, STICK_STATE]
    C_all = np.vstack([C_a, np.eye(len(A_a))[-1]])
    rms = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", C_all, P, C_all), 0.0))
    return dict(zip(names, rms.tolist(), strict=True))


def sampled_stick_rms(Ad: np.ndarray, Bu: np.ndarray, C: np.ndarray, Du: np.ndarray,
                      law: ControlLaw, dt: float, *, tau_n: float | None = None,
                      variance: float = STICK_VARIANCE) -> tuple[np.ndarray, np.ndarray]:
    """Stationary RMS of the surface commands u_k (rad) and of the states x_k (paper's units)
    of the sampled-data loop under the exactly sampled stick noise (see the module doc).

    Ad (n, n), Bu (n, m): the plant's ZOH matrices for the surfaces of ``law``; C (p, n) and
    Du (p, m): the measurement rows of the law's inputs and their surface feedthrough;
    dt (s) the sample time, tau_n (s) and variance ((rad/s)^2) the stick model. Raises
    ValueError if the sampled loop is not stable. ``tau_n`` None: the fitted value.
    """
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    if not (math.isfinite(dt) and dt > 0.0 and math.isfinite(tau_n) and tau_n > 0.0):
        raise ValueError(f"dt and tau_n must be positive and finite (s), got {dt!r}, {tau_n!r}")
    n, m = Bu.shape
    a = math.exp(-dt / tau_n)
    H = np.hstack([law.K_y @ C, law.K_y @ Du + law.K_u, np.reshape(law.K_c, (m, 1))])
    F = np.zeros((n + m + 1, n + m + 1))
    F[:n, :n] = Ad
    F[:n] += Bu @ H
    F[n:n + m] = H
    F[-1, -1] = a
    if np.max(np.abs(np.linalg.eigvals(F))) >= 1.0:
        raise ValueError("the sampled loop is not stable: no stationary covariance")
    g = np.zeros((n + m + 1, 1))
    g[-1, 0] = 1.0
    P = scipy.linalg.solve_discrete_lyapunov(F, variance * (1.0 - a * a) * (g @ g.T))
    P = 0.5 * (P + P.T)
    u_rms = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", H, P, H), 0.0))
    return u_rms, np.sqrt(np.maximum(np.diag(P)[:n], 0.0))
