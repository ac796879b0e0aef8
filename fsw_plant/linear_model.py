"""The linear model at one velocity as named arrays (numpy only; no python-control).

``linear_model`` gives what ``fsw_plant.model.linearize`` gives, A, B, C, D with the state,
input and output names under the attribute names python-control uses (``state_labels``,
``input_labels``, ``output_labels``), without building a ``control.StateSpace``: the node
processes use it, so that they start without importing python-control. Units and sign
conventions are those of ``fsw_plant.model``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.aircraft import Aircraft
from fsw_plant.model import INPUTS, batch_matrices, coefficients
from fsw_plant.parameters import ModelParameters


@dataclass(frozen=True)
class LinearModel:
    """x' = A x + B v, y = C x + D v at ``velocity_ft_s`` (inputs ``INPUTS``)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    output_labels: tuple[str, ...]
    velocity_ft_s: float

    @property
    def nstates(self) -> int:
        return len(self.state_labels)


def linear_model(velocity_ft_s: float, *, flexible: bool = True,
                 aircraft: Aircraft | None = None,
                 parameters: ModelParameters | None = None) -> LinearModel:
    """The rigid (4-state) or flexible (6-state) model at ``velocity_ft_s`` ft/s, sea level."""
    coef = coefficients(flexible=flexible, aircraft=aircraft, parameters=parameters)
    A, B, C, D = batch_matrices(coef, float(velocity_ft_s))
    return LinearModel(A[0], B[0], C[0], D[0], tuple(coef.states), tuple(INPUTS),
                       tuple(coef.outputs), float(velocity_ft_s))
