"""Quadratic synthesis of the pitch-rate-command SAS: the stochastic regulator, Eqs. (3)-(6).

The plant is augmented with the pilot stick, a stable first-order Gauss-Markov process
``d(delta_s)/dt = -delta_s / tau_n + v`` (the paper's Eq. 3 prints +1/tau_n: a misprint;
see docs/paper.md), whose value is the commanded pitch rate theta_c_dot. The cost is

    J = E[(q - q_c)^2 + w_d Z_T_dot^2 + w_z Z_T^2 + rho (gamma delta_a^2 + beta delta_c^2)]

(the elastic weights w_d = ``z_t_dot_weight``, (rad/s)^2 per (1/s)^2, and w_z =
``z_t_weight``, (rad/s)^2 per unit of Z_T, are the paper's closing suggestion; both default
to 0, the paper's Eq. 4, and a zero weight adds nothing to the cost). Its minimizer is
u = G_x x + G_thetac delta_s (the paper's sign, u = +G x; python-control returns K for
u = -K x, so G = -K). A surface whose weight is zero is not used at all: the
input set is reduced rather than given a tiny weight.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fsw_plant.names import indices
from fsw_plant.parameters import load_parameters

if TYPE_CHECKING:
    import control

STICK_STATE = "theta_c"
#: The elastic states an elastic weight of the cost acts on, by keyword.
ELASTIC_WEIGHT_STATES = {"z_t_dot_weight": "Z_T_dot", "z_t_weight": "Z_T"}


class SynthesisError(ValueError):
    """The regulator problem has no stabilizing solution or bad arguments."""


@dataclass(frozen=True)
class Design:
    """A state-feedback design u = G_x x + G_thetac theta_c (paper's sign convention).

    G_x has shape (surfaces, states); G_thetac shape (surfaces,). Gains are in rad of
    surface per unit of state (u0 is dimensionless, angles rad, rates rad/s).
    """

    G_x: np.ndarray
    G_thetac: np.ndarray
    surfaces: tuple[str, ...]
    states: tuple[str, ...]
    rho: float
    gamma: float
    beta: float
    tau_n: float
    velocity: float | None
    riccati: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    z_t_dot_weight: float = 0.0
    z_t_weight: float = 0.0

    @property
    def gains(self) -> np.ndarray:
        """[G_x G_thetac], shape (surfaces, states + 1)."""
        return np.hstack([self.G_x, self.G_thetac[:, None]])

    def gain(self, surface: str, state: str) -> float:
        """One gain by names; ``state`` may be 'theta_c' for the stick gain."""
        i = self.surfaces.index(surface)
        if state == STICK_STATE:
            return float(self.G_thetac[i])
        return float(self.G_x[i, self.states.index(state)])


def cost_surfaces(gamma: float, beta: float) -> tuple[str, ...]:
    """Surfaces with a positive weight (the others are removed from the problem)."""
    for name, w in (("gamma", gamma), ("beta", beta)):
        if not np.isfinite(w) or w < 0.0:
            raise SynthesisError(f"{name} must be finite and >= 0, got {w!r}")
    surfaces = tuple(s for s, w in (("flaperon", gamma), ("canard", beta)) if w > 0.0)
    if not surfaces:
        raise SynthesisError("at least one of gamma (flaperon) and beta (canard) must be > 0")
    return surfaces


def elastic_cost(states: tuple[str, ...], z_t_dot_weight: float = 0.0,
                 z_t_weight: float = 0.0) -> tuple[tuple[int, float], ...]:
    """(state index, weight) of the positive elastic weights of the cost (see the module doc).

    Raises SynthesisError for a negative or non-finite weight, or a positive one on a plant
    without that state (the rigid model has no Z_T).
    """
    out = []
    for key, value in (("z_t_dot_weight", z_t_dot_weight), ("z_t_weight", z_t_weight)):
        if not np.isfinite(value) or value < 0.0:
            raise SynthesisError(f"{key} must be finite and >= 0, got {value!r}")
        state = ELASTIC_WEIGHT_STATES[key]
        if value > 0.0:
            if state not in states:
                raise SynthesisError(f"{key} > 0 needs a plant with the state {state!r} "
                                     "(the flexible model)")
            out.append((states.index(state), float(value)))
    return tuple(out)


def augmented_problem(A: np.ndarray, B: np.ndarray, q_index: int, tau_n: float,
                      weights: np.ndarray, rho: float,
                      state_weights: tuple[tuple[int, float], ...] = ()):
    """(A_aug, B_aug, Q, R) of the stick-augmented regulator; arrays may be stacked (..., n, n).

    ``B`` holds only the used surfaces' columns; ``weights`` their gamma/beta;
    ``state_weights`` the (state index, weight) pairs of ``elastic_cost`` added to Q's diagonal.
    """
    n = A.shape[-1]
    m = B.shape[-1]
    batch = A.shape[:-2]
    A_aug = np.zeros((*batch, n + 1, n + 1))
    A_aug[..., :n, :n] = A
    A_aug[..., n, n] = -1.0 / tau_n
    B_aug = np.zeros((*batch, n + 1, m))
    B_aug[..., :n, :] = B
    e = np.zeros(n + 1)
    e[q_index] = 1.0
    e[n] = -1.0
    Q = np.outer(e, e)
    for index, weight in state_weights:
        Q[index, index] += weight
    R = rho * np.diag(weights)
    return A_aug, B_aug, Q, R


def check_scalars(rho: float, tau_n: float) -> None:
    """Raise SynthesisError unless rho > 0 and tau_n > 0 s are finite."""
    if not np.isfinite(rho) or rho <= 0.0:
        raise SynthesisError(f"rho must be finite and > 0, got {rho!r}")
    if not np.isfinite(tau_n) or tau_n <= 0.0:
        raise SynthesisError(f"tau_n must be finite and > 0 s, got {tau_n!r}")


def synthesize(
    plant: control.StateSpace,
    *,
    rho: float = 25.0,
    gamma: float = 0.0,
    beta: float = 1.0,
    tau_n: float | None = None,
    velocity: float | None = None,
    z_t_dot_weight: float = 0.0,
    z_t_weight: float = 0.0,
) -> Design:
    """Stochastic-regulator gains for ``plant`` (a named StateSpace from fsw_plant.linearize).

    Defaults are the paper's canard-only design (gamma = 0, beta = 1, rho = 25) with the
    fitted stick time constant (``stick_time_constant`` of the model parameters) and no
    elastic weight. Raises SynthesisError if the Riccati equation has no stabilizing solution.
    """
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    check_scalars(rho, tau_n)
    surfaces = cost_surfaces(gamma, beta)
    states = tuple(plant.state_labels)
    if "q" not in states:
        raise SynthesisError("plant has no state named 'q'")
    elastic = elastic_cost(states, z_t_dot_weight, z_t_weight)
    cols = indices(plant.input_labels, surfaces, "input")
    weights = np.array([gamma if s == "flaperon" else beta for s in surfaces])
    A_aug, B_aug, Q, R = augmented_problem(plant.A, plant.B[:, cols], states.index("q"),
                                           tau_n, weights, rho, elastic)
    try:
        import scipy.linalg  # on first use: the node processes start faster without it

        P = scipy.linalg.solve_continuous_are(A_aug, B_aug, Q, R)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise SynthesisError(f"Riccati equation not solvable: {err}") from None
    K = np.linalg.solve(R, B_aug.T @ P)
    G = -K
    n = len(states)
    closed = np.linalg.eigvals(plant.A + plant.B[:, cols] @ G[:, :n])
    if not np.all(np.isfinite(P)) or np.max(closed.real) >= 0.0:
        raise SynthesisError("Riccati solution does not stabilize the plant")
    return Design(G_x=G[:, :n], G_thetac=G[:, n], surfaces=surfaces, states=states, rho=rho,
                  gamma=gamma, beta=beta, tau_n=tau_n, velocity=velocity, riccati=P,
                  closed_loop_eigenvalues=closed, z_t_dot_weight=z_t_dot_weight,
                  z_t_weight=z_t_weight)


def riccati_residual(design: Design, plant: control.StateSpace) -> float:
    """Relative residual of the algebraic Riccati equation for ``design`` on ``plant``."""
    cols = indices(plant.input_labels, design.surfaces, "input")
    weights = np.array([design.gamma if s == "flaperon" else design.beta
                        for s in design.surfaces])
    elastic = elastic_cost(design.states, design.z_t_dot_weight, design.z_t_weight)
    A, B, Q, R = augmented_problem(plant.A, plant.B[:, cols], design.states.index("q"),
                                   design.tau_n, weights, design.rho, elastic)
    P = design.riccati
    res = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T @ P) + Q
    scale = np.linalg.norm(A.T @ P) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale)
