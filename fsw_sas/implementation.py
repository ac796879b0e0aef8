"""Implementations of a design: state feedback (Eq. 6) and output feedback (Eqs. 8, 9, 12).

Output feedback measures y = (u0, n_z, theta, q) = C x + D u. The output gains follow from the
state gains at the design condition, Eq. (8):

    G_y = (I + G_x C^-1 D)^-1 G_x C^-1,   G_thetac,y = (I + G_x C^-1 D)^-1 G_thetac

(the stick gain is transformed too, so that output and state feedback are the same law at the
design point, stick included). At any flight condition, rigid or flexible, the law
u = G_y y + G_thetac,y theta_c with y = C x + D u (+ D_gust w) gives Eqs. (9)/(12):

    u = (I - G_y D)^-1 (G_y C x + G_y D_gust w + G_thetac,y theta_c).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fsw_plant.model import DISTURBANCES, MEASUREMENTS
from fsw_plant.names import indices
from fsw_sas.control_law import ControlLaw
from fsw_sas.synthesis import STICK_STATE, Design

if TYPE_CHECKING:
    import control


class ImplementationError(ValueError):
    """A law cannot be implemented on the given plant (singular C, missing names...)."""


def _columns(plant: control.StateSpace, inputs: tuple[str, ...]) -> list[int]:
    try:
        return indices(plant.input_labels, inputs, "plant input")
    except KeyError as err:
        raise ImplementationError(err.args[0]) from None


def _rows(plant: control.StateSpace, outputs: tuple[str, ...]) -> list[int]:
    try:
        return indices(plant.output_labels, outputs, "plant output")
    except KeyError as err:
        raise ImplementationError(err.args[0]) from None


def output_gains(G_x: np.ndarray, G_thetac: np.ndarray, C: np.ndarray,
                 D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (8) on arrays, stacked over leading dimensions: (G_y, G_thetac,y).

    G_x (..., m, n), G_thetac (..., m), C (..., n, n) square, D (..., n, m). Returns
    G_y (..., m, n) and G_thetac,y (..., m). Raises ImplementationError if a C is singular
    (condition number above 1e12).
    """
    cond = np.linalg.cond(C)
    if np.any(~(cond <= 1e12)):
        raise ImplementationError(f"C is singular (condition number {np.max(cond):.3g})")
    GC = np.swapaxes(np.linalg.solve(np.swapaxes(C, -1, -2), np.swapaxes(G_x, -1, -2)), -1, -2)
    left = np.eye(G_x.shape[-2]) + GC @ D
    G_y = np.linalg.solve(left, GC)
    G_c = np.linalg.solve(left, G_thetac[..., None])[..., 0]
    return G_y, G_c


def output_feedback_gains(G_y: np.ndarray, G_thetac: np.ndarray, C: np.ndarray,
                          D_s: np.ndarray, D_w: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eqs. (9)/(12) on arrays, stacked over leading dimensions: the law u = G_y y +
    G_thetac theta_c with y = C x + D_s u + D_w w, solved for u = K_x x + K_w w + K_c theta_c.

    G_y (..., m, p), G_thetac (..., m), C (..., p, n), D_s (..., p, m), D_w (..., p, d).
    Returns K_x (..., m, n), K_w (..., m, d), K_c (..., m). Raises ImplementationError if an
    I - G_y D_s is singular (condition number above 1e12).
    """
    loop = np.eye(G_y.shape[-2]) - G_y @ D_s
    cond = np.linalg.cond(loop)
    if np.any(~(cond <= 1e12)):
        raise ImplementationError("I - G_y D is singular: the algebraic loop has no solution")
    K_x = np.linalg.solve(loop, G_y @ C)
    K_w = np.linalg.solve(loop, G_y @ D_w)
    K_c = np.linalg.solve(loop, np.asarray(G_thetac)[..., None])[..., 0]
    return K_x, K_w, K_c


def output_feedback_law(design: Design, plant: control.StateSpace,
                        outputs: tuple[str, ...] = MEASUREMENTS,
                        description: str = "") -> ControlLaw:
    """Eq. (8): output gains from the state gains with C, D of ``plant`` (the design model);
    the law carries that D (its surface columns) as its feedthrough D_m.

    C (outputs x states) must be square and invertible: the rigid design model with
    y = (u0, n_z, theta, q), or the flexible one with all six outputs (u0, n_z, theta, q,
    Z_T, Z_T_dot). Raises ImplementationError otherwise.
    """
    if tuple(plant.state_labels) != design.states:
        raise ImplementationError("plant states differ from the design's states")
    rows = _rows(plant, outputs)
    C = plant.C[rows]
    D = plant.D[np.ix_(rows, _columns(plant, design.surfaces))]
    if C.shape[0] != C.shape[1]:
        raise ImplementationError(
            f"C is {C.shape[0]}x{C.shape[1]}, not square: Eq. (8) needs C^-1; use one output "
            "per state (rigid model: the 4 measurements; flexible: all 6 outputs)")
    G_y, G_c = output_gains(design.G_x, design.G_thetac, C, D)
    return ControlLaw(design.surfaces, tuple(outputs), G_y, G_c, D, description)


def _closed_system(plant, surfaces, K_x, K_w, K_c, name):
    """Named closed loop for u = K_x x + K_w w + K_c theta_c; inputs (theta_c, gust)."""
    cols = _columns(plant, surfaces)
    w_cols = _columns(plant, DISTURBANCES)
    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    Bs, Bw = B[:, cols], B[:, w_cols]
    Ds, Dw = D[:, cols], D[:, w_cols]
    A_cl = A + Bs @ K_x
    B_cl = np.hstack([Bs @ K_c[:, None], Bw + Bs @ K_w])
    C_cl = np.vstack([C + Ds @ K_x, K_x])
    D_cl = np.vstack([np.hstack([Ds @ K_c[:, None], Dw + Ds @ K_w]),
                      np.hstack([K_c[:, None], K_w])])
    import control  # on first use: it costs about 1 s to import

    return control.ss(A_cl, B_cl, C_cl, D_cl, states=list(plant.state_labels),
                      inputs=[STICK_STATE, *DISTURBANCES],
                      outputs=[*plant.output_labels, *surfaces], name=name)


def state_feedback_loop(plant: control.StateSpace, design: Design) -> control.StateSpace:
    """Eq. (6): u = G_x x + G_thetac theta_c on ``plant`` (same states as the design).

    The result has inputs (theta_c, gust) and outputs the plant's outputs then the surfaces.
    """
    if tuple(plant.state_labels) != design.states:
        raise ImplementationError(
            "state feedback needs the design's states on the plant; use output feedback to "
            "fly a rigid design on the flexible aircraft")
    m = len(design.surfaces)
    return _closed_system(plant, design.surfaces, design.G_x, np.zeros((m, 1)),
                          design.G_thetac, "state_feedback")


def _output_feedback_state_gains(plant, law: ControlLaw
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows = _rows(plant, law.measurements)
    cols = _columns(plant, law.surfaces)
    w_cols = _columns(plant, DISTURBANCES)
    C, Ds, Dw = plant.C[rows], plant.D[np.ix_(rows, cols)], plant.D[np.ix_(rows, w_cols)]
    return output_feedback_gains(law.G_y, law.G_thetac, C, Ds, Dw)


def output_feedback_matrix(plant, law: ControlLaw) -> np.ndarray:
    """The closed-loop A + B_s K_x of Eqs. (9)/(12) (numpy only): ``plant`` is a named model,
    a ``control.StateSpace`` or a ``fsw_plant.linear_model.LinearModel``."""
    K_x, _, _ = _output_feedback_state_gains(plant, law)
    return np.asarray(plant.A) + np.asarray(plant.B)[:, _columns(plant, law.surfaces)] @ K_x


def output_feedback_loop(plant: control.StateSpace, law: ControlLaw) -> control.StateSpace:
    """Eqs. (9)/(12): the continuous output-feedback law on ``plant`` (any velocity, rigid or
    flexible; the law's D_m plays no part: the loop is solved with the plant's own D)."""
    K_x, K_w, K_c = _output_feedback_state_gains(plant, law)
    return _closed_system(plant, law.surfaces, K_x, K_w, K_c, "output_feedback")
