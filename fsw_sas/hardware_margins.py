"""Margins, stability and boundaries of frame laws on hardware, at the flight computer's frame.

The loop is the plant of fsw_plant.hardware.plant read and commanded once a frame of T s:
exactly (the plant's zero-order-hold steps compose into the frame's), with the command of
frame j acting from t_j + d T + eps (fsw_plant.hardware.computer.split),

    z_{j+1} = Phi z_j + G0 u_{j-d} + G1 u_{j-d-1},   y_j = C z_j,
    Phi = e^(A T), G0 = int_0^(T-eps) e^(A s) ds B, G1 = e^(A (T-eps)) int_0^eps e^(A s) ds B

(no output depends on a command: the surfaces are states; the gust, noise and limits play no
part here), and the frame law u_j = K_y y_j + K_s s_j, s_{j+1} = A_s s_j + B_s u_j
(fsw_sas.frame_law). The plant's frequency response is fsw_sas.margins.frequency_response at
Sampling(T, delay) (the same modified z-transform).

Margins are taken at the servo inputs, as fsw_sas.margins takes them at the surface inputs:
a disturbance d added to the command the servos receive, v = u + d, while the computer's own
state still sees u. From y to u the computer is K(z) = (I - H(z))^-1 K_y with
H(z) = K_s (zI - A_s)^-1 B_s, and the input sensitivity is S = (I - K P)^-1 =
(X - K_y P)^-1 X, X = I - H(z). ``FrameLoop`` is that loop as fsw_sas.margins' ``Loop``:
disk margins (balanced, loop at a time and multiloop) and classical margins follow from S
with its ``margins_of`` on its sampled grid (0 to pi/T), in its ``Margins`` type; an
unstable nominal loop has every margin 0.

Boundaries: the roots z of the closed-loop transition matrix (state: z, the commands on their
way u_{j-1}..u_{j-h}, the law's state), as fsw_sas.flutter's ``Roots`` (the aircraft's states
first), so that fsw_sas.flutter.first_instability finds and names the first instability from
the design velocity.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fsw_plant.hardware.augmented import hardware_model
from fsw_plant.hardware.profiles import HardwareProfile
from fsw_plant.model import SURFACES
from fsw_plant.names import indices
from fsw_plant.sampled_plant import discretize
from fsw_sas.frame_law import FrameLaw
from fsw_sas.frequency_response import ModalResponse, frequency_grid
from fsw_sas.margins import Margins, margins_of
from fsw_sas.zoh import MAX_MODAL_CONDITION, Sampling


@dataclass(frozen=True)
class FrameLoopArrays:
    """Frame laws flown on a hardware profile at N velocities (ft/s), stacked.

    A (N, n, n), B (N, n, m) the command columns of the law's surfaces, C (N, p, n) the
    law's measurement rows of the augmented model; the laws' K_y (N, m, p), K_s (N, m, r)
    and their shared A_s (r, r), B_s (r, m); T = ``frame`` s and ``delay`` s; ``states`` the
    augmented model's (the aircraft's ``aircraft_states`` first)."""

    velocities: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    K_y: np.ndarray
    K_s: np.ndarray
    A_s: np.ndarray
    B_s: np.ndarray
    frame: float
    delay: float
    surfaces: tuple[str, ...]
    states: tuple[str, ...]
    aircraft_states: tuple[str, ...]

    @property
    def sampling(self) -> Sampling:
        return Sampling(self.frame, self.delay)


def frame_loop_arrays(profile: HardwareProfile, velocities, laws: FrameLaw | Sequence[FrameLaw],
                      dt: float, *, flexible: bool = True) -> FrameLoopArrays:
    """``laws`` (one law for every velocity, or one per velocity, all with the same surfaces,
    measurements and state) on ``profile`` at ``velocities`` ft/s, plant step ``dt`` s."""
    v = np.atleast_1d(np.asarray(velocities, dtype=float))
    laws = [laws] * len(v) if isinstance(laws, FrameLaw) else list(laws)
    if len(laws) != len(v):
        raise ValueError(f"{len(laws)} laws for {len(v)} velocities")
    law = laws[0]
    model = hardware_model(v, profile, flexible=flexible)
    rows = indices(model.outputs, law.measurements, "measurement")
    cols = indices(SURFACES, law.surfaces, "surface")
    computer = profile.computer
    computer.frame_steps(dt)
    return FrameLoopArrays(
        velocities=v, A=model.A, B=model.B[:, :, cols], C=model.C[:, rows],
        K_y=np.stack([x.K_y for x in laws]), K_s=np.stack([x.K_s for x in laws]),
        A_s=law.A_s, B_s=law.B_s, frame=computer.frame(dt), delay=computer.delay_s,
        surfaces=law.surfaces, states=model.states, aircraft_states=model.aircraft_states)


def frame_plant(arrays: FrameLoopArrays) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Phi, G0, G1) of the plant over one frame (module doc), stacked (N, ...)."""
    T = arrays.frame
    _, eps = arrays.sampling.steps
    Phi, _ = discretize(arrays.A, arrays.B, T)
    head, G0 = discretize(arrays.A, arrays.B, T - eps)
    G1 = head @ discretize(arrays.A, arrays.B, eps)[1] if eps > 0.0 else np.zeros_like(G0)
    return Phi, G0, G1


def frame_closed_loop(arrays: FrameLoopArrays, plant: tuple[np.ndarray, ...] | None = None
                      ) -> np.ndarray:
    """Transition matrices (N, n + m h + r, ...) of the closed loops, N = len(K_y); state
    (z_j, u_{j-1}, .., u_{j-h}, s_j) with h = d + (1 if eps > 0 else 0). ``plant``: its
    ``frame_plant`` if known (stacked like the arrays' A, or one for every law)."""
    Phi, G0, G1 = frame_plant(arrays) if plant is None else plant
    _, n, m = arrays.B.shape
    N = len(arrays.K_y)
    d, eps = arrays.sampling.steps
    h = d + (1 if eps > 0.0 else 0)
    r = len(arrays.A_s)
    size = n + m * h + r
    # u_j = K_y C z_j + K_s s_j as a row over the state
    U = np.zeros((N, m, size))
    U[:, :, :n] = arrays.K_y @ arrays.C
    U[:, :, n + m * h:] = arrays.K_s

    def hist(i: int) -> slice:
        return slice(n + m * (i - 1), n + m * i)
    F = np.zeros((N, size, size))
    F[:, :n, :n] = Phi
    if d == 0:
        F[:, :n] += G0 @ U
    else:
        F[:, :n, hist(d)] += G0
    if eps > 0.0:
        F[:, :n, hist(d + 1)] += G1
    if h:
        F[:, hist(1)] = U
        for i in range(2, h + 1):
            F[:, hist(i), hist(i - 1)] = np.eye(m)
    F[:, n + m * h:] = arrays.B_s @ U
    F[:, n + m * h:, n + m * h:] += arrays.A_s
    return F


def frame_spectral_radius(arrays: FrameLoopArrays) -> np.ndarray:
    """(N,) spectral radius of the closed loops (< 1: stable)."""
    return np.abs(np.linalg.eigvals(frame_closed_loop(arrays))).max(axis=1)


def _computer_response(arrays: FrameLoopArrays, omega: np.ndarray) -> np.ndarray:
    """X(z) = I - K_s (zI - A_s)^-1 B_s at omega (N, W) rad/s: (N, W, m, m); through the
    eigen-decomposition of the shared A_s (dense solves if its eigenvectors are
    ill-conditioned, as for a shift register of whole-frame delays)."""
    m = arrays.B.shape[-1]
    r = len(arrays.A_s)
    eye = np.eye(m)
    if r == 0:
        return np.broadcast_to(eye, (*omega.shape, m, m)).copy()
    z = np.exp(1j * omega * arrays.frame)
    lam, V = np.linalg.eig(arrays.A_s)
    if np.linalg.cond(V) <= MAX_MODAL_CONDITION:
        left = arrays.K_s @ V                                       # (N, m, r)
        right = np.linalg.solve(V, arrays.B_s)                      # (r, m)
        weights = 1.0 / (z[..., None] - lam)                        # (N, W, r)
        return eye - np.einsum("nmr,nwr,rk->nwmk", left, weights, right)
    resolvent = np.linalg.solve(z[..., None, None] * np.eye(r) - arrays.A_s, arrays.B_s)
    return eye - np.einsum("nmr,nwrk->nwmk", arrays.K_s, resolvent)


class FrameLoop:
    """The frame loops of ``arrays`` as fsw_sas.margins' ``Loop`` (module doc)."""

    continuous = False

    def __init__(self, arrays: FrameLoopArrays) -> None:
        N, _, m = arrays.B.shape
        self.arrays = arrays
        self.upper = np.pi / arrays.frame
        self.stable = frame_spectral_radius(arrays) < 1.0
        self._response = ModalResponse(arrays.A, arrays.B, arrays.C,
                                       np.zeros((N, arrays.C.shape[1], m)), left=arrays.K_y)

    def sensitivity(self, omega: np.ndarray) -> np.ndarray:
        """S = (X - K_y P)^-1 X (N, W, m, m) at omega (W,) or (N, W) rad/s."""
        N = len(self.stable)
        w = np.broadcast_to(np.asarray(omega, dtype=float), (N, np.shape(omega)[-1]))
        X = _computer_response(self.arrays, w)
        return np.linalg.solve(X - self._response(w, self.arrays.sampling), X)


def frame_margins(arrays: FrameLoopArrays, omega: np.ndarray | None = None) -> Margins:
    """Margins at the servo inputs of the frame loops (module doc); the delay margin is
    NaN (a sampled loop)."""
    omega = frequency_grid(arrays.frame) if omega is None else np.asarray(omega, dtype=float)
    return margins_of(FrameLoop(arrays), omega, arrays.surfaces)


def frame_roots(profile: HardwareProfile, law: FrameLaw, dt: float, *, flexible: bool = True):
    """fsw_sas.flutter ``Roots`` of ``law`` (fixed) on ``profile`` against velocity: the roots z
    of the frame loop's transition matrix and their eigenvectors."""
    def roots(v, vectors=True):
        F = frame_closed_loop(frame_loop_arrays(profile, v, law, dt, flexible=flexible))
        return np.linalg.eig(F) if vectors else (np.linalg.eigvals(F), None)
    return roots
