"""Design with the hardware at the outset: the paper's regulator on the servo-augmented model,
optimal over the flight computer's frame-held, delayed commands.

The paper's cost (fsw_sas.synthesis: J = E[(q - theta_c)^2 + w_d Z_T_dot^2 + w_z Z_T^2 +
rho (gamma c_a^2 + beta c_c^2)], the stick a Gauss-Markov theta_c) is kept, in continuous
time, with the surfaces replaced by what the computer can command: the servo commands c,
held over each frame and reaching the servos ``delay`` after the frame instant. The design
model is the aircraft with its servos (the sensors' filters are left out: the law is
implemented from their readings as if they were exact; fsw_sas.hardware_margins measures what
that costs), X = (x, sigma), X' = A_X X + B_X c. Over frame j the servos hold u_{j-d-1} for
eps s and u_{j-d} for T - eps (fsw_plant.hardware.computer), so on the frame state

    xi_j = (x_j, sigma_j, u_{j-1}, .., u_{j-h}, theta_c,j)

the cost integrated exactly over the frame (Van Loan's integrals of each of the two held
segments) is a discrete quadratic form in (xi_j, u_j) with a cross term, and the optimal
frame law u_j = -K xi_j solves a discrete algebraic Riccati equation. The stick's noise
adds a constant to J and leaves K unchanged (certainty equivalence), as in the paper.

Implemented from the same measurements as the paper's law: the computer keeps sigma and the
commands on their way in its own servo model (fsw_sas.frame_law.surface_model, the same
state in the same order), and reads x from the six outputs (four for a rigid design) with
the surfaces' feedthrough removed, x_j = C^-1 (y_j - D_s delta_hat_j), so that

    u_j = -K_x C^-1 y_j - (K_sigma - K_x C^-1 D_s C_v) sigma_j - K_h h_j - K_theta theta_c,j

is a ``FrameLaw``: K_y = -K_x C^-1, K_s = [K_x C^-1 D_s C_v - K_sigma, -K_h],
K_c = -K_theta.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg

from fsw_plant.hardware.profiles import HardwareProfile
from fsw_plant.hardware.servo import ServoBlocks, servo_blocks
from fsw_plant.model import INPUTS, MEASUREMENTS, linearize
from fsw_plant.names import indices
from fsw_plant.parameters import load_parameters
from fsw_sas.frame_law import FrameLaw, surface_model
from fsw_sas.schedule import FLEXIBLE_OUTPUTS
from fsw_sas.synthesis import (
    SynthesisError,
    check_scalars,
    cost_surfaces,
    elastic_cost,
)


@dataclass(frozen=True)
class HardwareDesign:
    """A frame law designed on the hardware: the gain K on xi (module doc), the Riccati
    solution P, the law, and the design's frame closed-loop eigenvalues (of xi without the
    stick)."""

    K: np.ndarray
    riccati: np.ndarray
    law: FrameLaw
    eigenvalues: np.ndarray
    velocity: float
    weights: dict

    def cost_to_go(self, xi: np.ndarray) -> float:
        """The optimal cost xi' P xi from the frame state ``xi`` (no stick noise)."""
        xi = np.asarray(xi, dtype=float)
        return float(xi @ self.riccati @ xi)


def _van_loan(M: np.ndarray, W: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^(M h), int_0^h e^(M' t) W e^(M t) dt)."""
    k = len(M)
    if h == 0.0:
        return np.eye(k), np.zeros((k, k))
    big = np.zeros((2 * k, 2 * k))
    big[:k, :k], big[:k, k:], big[k:, k:] = -M.T, W, M
    E = scipy.linalg.expm(big * h)
    Phi = E[k:, k:]
    return Phi, Phi.T @ E[:k, k:]


def _dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray
          ) -> np.ndarray:
    """The stabilizing solution of the discrete Riccati equation with cross term N: scipy's,
    or SLICOT's (through python-control) where scipy's reordering fails on an ill-conditioned
    pencil. SynthesisError if neither solves it."""
    try:
        return scipy.linalg.solve_discrete_are(A, B, Q, R, s=N)
    except (np.linalg.LinAlgError, ValueError):
        pass
    import control  # on first use: it costs about 1 s to import

    try:
        return np.asarray(control.dare(A, B, Q, R, N)[0])
    except (np.linalg.LinAlgError, ValueError, control.ControlArgument) as err:
        raise SynthesisError(f"Riccati equation not solvable: {err}") from None


def _continuous_cost(plant, servos: ServoBlocks, surfaces: tuple[str, ...], weights: dict,
                     tau_n: float) -> tuple[np.ndarray, np.ndarray]:
    """(M, W): Y = (x, sigma, theta_c, c held) with Y' = M Y, and the cost integrand Y' W Y:
    the paper's (fsw_sas.synthesis) on the commands, plus ``rate_weight`` on each servo
    rate."""
    states = tuple(plant.state_labels)
    n, k, m = len(states), len(servos.A), len(surfaces)
    nx = n + k
    cols = indices(INPUTS, surfaces, "input")
    M = np.zeros((nx + 1 + m, nx + 1 + m))
    M[:n, :n], M[:n, n:nx] = np.asarray(plant.A), np.asarray(plant.B)[:, cols] @ servos.C
    M[n:nx, n:nx], M[n:nx, nx + 1:] = servos.A, servos.B
    M[nx, nx] = -1.0 / tau_n
    e = np.zeros(nx + 1 + m)
    e[states.index("q")], e[nx] = 1.0, -1.0
    W = np.outer(e, e)
    for index, weight in elastic_cost(states, weights["z_t_dot_weight"],
                                      weights["z_t_weight"]):
        W[index, index] += weight
    R = [weights["gamma"] if s == "flaperon" else weights["beta"] for s in surfaces]
    W[nx + 1:, nx + 1:] = weights["rho"] * np.diag(R)
    rates = np.zeros((m, nx + 1 + m))
    rates[:, n:nx], rates[:, nx + 1:] = servos.C_rate, servos.D_rate
    return M, W + weights["rate_weight"] * rates.T @ rates


def _frame_problem(M: np.ndarray, W: np.ndarray, nx: int, m: int, frame: float, d: int,
                   eps: float) -> tuple[np.ndarray, ...]:
    """(Ad, Bd, Q, N, R) of the discrete problem on xi = (x, sigma, u_{j-1}..u_{j-h},
    theta_c) and u_j: the two held segments of a frame (module doc)."""
    h = d + (1 if eps > 0.0 else 0)
    size, th = nx + m * h + 1, nx + m * h

    def hist(i: int) -> slice:
        return slice(nx + m * (i - 1), nx + m * i)
    # maps from (xi, u) to each segment's Y = (x, sigma, theta_c, held)
    P1 = np.zeros((nx + 1 + m, size + m))
    P1[:nx, :nx] = np.eye(nx)
    P1[nx, th] = 1.0
    if eps > 0.0:
        P1[nx + 1:, hist(d + 1)] = np.eye(m)
    Phi1, Q1 = _van_loan(M, W, eps)
    P2 = np.zeros((nx + 1 + m, size + m))
    P2[:nx + 1] = (Phi1 @ P1)[:nx + 1]
    if d == 0:
        P2[nx + 1:, size:] = np.eye(m)
    else:
        P2[nx + 1:, hist(d)] = np.eye(m)
    Phi2, Q2 = _van_loan(M, W, frame - eps)
    stage = P1.T @ Q1 @ P1 + P2.T @ Q2 @ P2
    stage = 0.5 * (stage + stage.T)
    end = (Phi2 @ P2)[:nx + 1]                               # (x, sigma, theta)_{j+1}
    F = np.zeros((size, size + m))
    F[:nx], F[th] = end[:nx], end[nx]
    if h:
        F[hist(1), size:] = np.eye(m)
        for i in range(2, h + 1):
            F[hist(i), hist(i - 1)] = np.eye(m)
    return F[:, :size], F[:, size:], stage[:size, :size], stage[:size, size:], \
        stage[size:, size:]


def design_on_hardware(profile: HardwareProfile, velocity: float, dt: float, *,
                       flexible: bool = True, rho: float = 25.0, gamma: float = 0.0,
                       beta: float = 1.0, tau_n: float | None = None,
                       z_t_dot_weight: float = 0.0, z_t_weight: float = 0.0,
                       rate_weight: float = 0.0, description: str = "") -> HardwareDesign:
    """The frame law minimizing the paper's cost on ``profile`` at ``velocity`` ft/s
    (weights as fsw_sas.synthesis.synthesize; ``rate_weight`` on each servo's rate squared,
    per (rad/s)^2; plant step ``dt`` s for the computer's timing). Raises SynthesisError if
    the Riccati equation has no stabilizing solution."""
    if profile.ideal:
        raise SynthesisError("the ideal profile has no servos: use fsw_sas.synthesis")
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    check_scalars(rho, tau_n)
    if not (np.isfinite(rate_weight) and rate_weight >= 0.0):
        raise SynthesisError(f"rate_weight must be finite and >= 0, got {rate_weight!r}")
    surfaces = cost_surfaces(gamma, beta)
    weights = {"rho": rho, "gamma": gamma, "beta": beta, "tau_n": tau_n,
               "z_t_dot_weight": z_t_dot_weight, "z_t_weight": z_t_weight,
               "rate_weight": rate_weight}
    plant = linearize(float(velocity), flexible=flexible)
    servos = servo_blocks([profile.servos[s] for s in surfaces], surfaces)
    n, m, nx = plant.nstates, len(surfaces), plant.nstates + len(servos.A)
    M, W = _continuous_cost(plant, servos, surfaces, weights, tau_n)
    d, eps = profile.computer.split(dt)
    Ad, Bd, Q, N, R = _frame_problem(M, W, nx, m, profile.computer.frame(dt), d, eps)
    P = _dare(Ad, Bd, Q, R, N)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad + N.T)
    th = len(Ad) - 1
    closed = np.linalg.eigvals((Ad - Bd @ K)[:th, :th])
    if not np.all(np.isfinite(K)) or np.max(np.abs(closed)) >= 1.0:
        raise SynthesisError("Riccati solution does not stabilize the frame loop")
    outputs = FLEXIBLE_OUTPUTS if flexible else MEASUREMENTS
    rows = indices(plant.output_labels, outputs, "output")
    cols = indices(INPUTS, surfaces, "input")
    C_inv = np.linalg.inv(np.asarray(plant.C)[rows])
    model = surface_model(profile, surfaces, dt, tuple(outputs),
                          np.asarray(plant.D)[np.ix_(rows, cols)])
    own = np.zeros((m, len(model.A)))          # -K on the computer's own states
    own[:, :nx - n] = -K[:, n:nx]
    if th > nx:
        own[:, -(th - nx):] = -K[:, nx:th]
    law = FrameLaw(surfaces, tuple(outputs), -K[:, :n] @ C_inv, own + K[:, :n] @ C_inv @ model.C_y,
                   -K[:, th], model.A, model.B, model.states,
                   description or f"{'+'.join(surfaces)} designed on {profile.name} at "
                   f"{velocity:g} ft/s, rho {rho:g}")
    return HardwareDesign(K, P, law, closed, float(velocity), weights)


@dataclass(frozen=True)
class HardwareSchedule:
    """Frame laws designed at increasing ``velocities`` (ft/s) with the same weights,
    interpolated linearly in V between them (clamped at the ends), as the gain scheduler
    interpolates the paper's laws."""

    velocities: np.ndarray
    laws: tuple[FrameLaw, ...]

    def at(self, velocity: float) -> FrameLaw:
        v = self.velocities
        i = int(np.clip(np.searchsorted(v, velocity) - 1, 0, len(v) - 2))
        return self.laws[i].blend(self.laws[i + 1], (velocity - v[i]) / (v[i + 1] - v[i]))

    def law(self, velocity: float, description: str) -> FrameLaw:
        """The law at ``velocity`` ft/s named ``description``, as the gain scheduler pushes
        it (ValueError off the grid, as fsw_sas.schedule.GainSchedule.law)."""
        low, high = float(self.velocities[0]), float(self.velocities[-1])
        if not low <= velocity <= high:
            raise ValueError(f"velocity {velocity:g} ft/s is outside the schedule's grid "
                             f"[{low:g}, {high:g}] ft/s")
        return replace(self.at(velocity), description=description)


def schedule_on_hardware(profile: HardwareProfile, velocities, dt: float, **weights
                         ) -> HardwareSchedule:
    """``design_on_hardware`` at each of ``velocities`` (two or more, increasing) with
    ``weights`` (its keywords)."""
    v = np.asarray(velocities, dtype=float)
    if len(v) < 2 or np.any(np.diff(v) <= 0.0):
        raise ValueError("a schedule needs two or more increasing velocities")
    return HardwareSchedule(v, tuple(design_on_hardware(profile, float(x), dt, **weights).law
                                     for x in v))
