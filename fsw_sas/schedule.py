"""Gain schedule: output-feedback gains synthesized over a velocity grid, interpolated.

Each grid point holds the paper's output-feedback law (Eq. 8) of the stochastic-regulator
design at that velocity: on the rigid model with y = (u0, n_z, theta, q), or, with
``flexible=True``, on the flexible model with all six outputs (u0, n_z, theta, q, Z_T,
Z_T_dot) so that C is square. ``synthesize_schedule`` solves all grid points at once
(fsw_sas.riccati.care_batch); ``synthesize_schedule_scipy`` is the one-at-a-time reference
(scipy.linalg.solve_continuous_are through fsw_sas.synthesis.synthesize).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsw_plant.linear_model import linear_model
from fsw_plant.model import (
    MEASUREMENTS,
    SURFACES,
    linearize,
    linearize_batch,
    output_names,
    state_names,
)
from fsw_plant.names import indices
from fsw_plant.parameters import load_parameters
from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_law, output_gains
from fsw_sas.riccati import RiccatiError, care_batch
from fsw_sas.synthesis import (
    SynthesisError,
    augmented_problem,
    check_scalars,
    cost_surfaces,
    elastic_cost,
    synthesize,
)

#: Outputs fed back by a flexible-model design (C square for the 6-state model).
FLEXIBLE_OUTPUTS = output_names(("bending",))


class ScheduleFileError(ValueError):
    """A saved schedule cannot be read; the message names the file and the field."""


@dataclass(frozen=True)
class GainSchedule:
    """Output-feedback gains G_y (N, m, p) and G_thetac (N, m) at ``velocities`` (ft/s).

    Gains use the paper's sign, u = G_y y + G_thetac theta_c (rad of surface per unit of
    output; theta_c in rad/s). ``flexible`` says which model the designs were made on;
    ``z_t_dot_weight`` and ``z_t_weight`` are the elastic weights of the cost
    (fsw_sas.synthesis; 0 = the paper's cost).
    """

    velocities: np.ndarray
    G_y: np.ndarray
    G_thetac: np.ndarray
    surfaces: tuple[str, ...]
    outputs: tuple[str, ...]
    rho: float
    gamma: float
    beta: float
    tau_n: float
    flexible: bool = False
    z_t_dot_weight: float = 0.0
    z_t_weight: float = 0.0

    def law(self, velocity: float, description: str = "") -> ControlLaw:
        """The law at ``velocity`` ft/s, linearly interpolated between grid points, with the
        surface feedthrough of the design model at ``velocity`` (ValueError off the grid)."""
        v = self.velocities
        if not v[0] <= velocity <= v[-1]:
            raise ValueError(
                f"velocity {velocity:g} ft/s is outside the schedule [{v[0]:g}, {v[-1]:g}]")
        k = int(np.clip(np.searchsorted(v, velocity) - 1, 0, len(v) - 2))
        w = (velocity - v[k]) / (v[k + 1] - v[k])
        G_y = (1.0 - w) * self.G_y[k] + w * self.G_y[k + 1]
        G_c = (1.0 - w) * self.G_thetac[k] + w * self.G_thetac[k + 1]
        plant = linear_model(velocity, flexible=self.flexible)
        rows = indices(plant.output_labels, self.outputs, "output")
        cols = indices(plant.input_labels, self.surfaces, "input")
        return ControlLaw(self.surfaces, self.outputs, G_y, G_c,
                          np.asarray(plant.D)[np.ix_(rows, cols)], description)

    def save(self, path: str | Path) -> None:
        """Write the schedule as JSON (read back with ``GainSchedule.load``)."""
        doc = {
            "velocities_ft_s": self.velocities.tolist(),
            "surfaces": list(self.surfaces), "outputs": list(self.outputs),
            "rho": self.rho, "gamma": self.gamma, "beta": self.beta, "tau_n": self.tau_n,
            "flexible": self.flexible,
            "z_t_dot_weight": self.z_t_dot_weight, "z_t_weight": self.z_t_weight,
            "G_y": self.G_y.tolist(), "G_thetac": self.G_thetac.tolist(),
        }
        Path(path).write_text(json.dumps(doc, indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> GainSchedule:
        """Read a schedule written by ``save``; raises ScheduleFileError naming file and field."""
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except OSError as err:
            raise ScheduleFileError(f"{path}: cannot read: {err.strerror or err}") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ScheduleFileError(f"{path}: not valid JSON (truncated or corrupt?): {err}"
                                    ) from None
        if not isinstance(doc, dict):
            raise ScheduleFileError(f"{path}: top level must be a JSON object")
        reader = _Fields(path, doc)
        v = reader.array("velocities_ft_s", 1)
        if len(v) < 2 or np.any(np.diff(v) <= 0.0) or np.any(v <= 0.0):
            raise ScheduleFileError(f"{path}: field 'velocities_ft_s' must be a strictly "
                                    "increasing list of >= 2 positive velocities")
        surfaces = reader.names("surfaces")
        unknown = [s for s in surfaces if s not in SURFACES]
        if unknown or not surfaces:
            raise ScheduleFileError(f"{path}: field 'surfaces' must name some of "
                                    f"{list(SURFACES)}, got {surfaces}")
        outputs = reader.names("outputs")
        G_y = reader.array("G_y", 3)
        G_c = reader.array("G_thetac", 2)
        expected = (len(v), len(surfaces), len(outputs))
        if G_y.shape != expected:
            raise ScheduleFileError(f"{path}: field 'G_y' has shape {G_y.shape}, expected "
                                    f"{expected} (velocities, surfaces, outputs)")
        if G_c.shape != expected[:2]:
            raise ScheduleFileError(f"{path}: field 'G_thetac' has shape {G_c.shape}, "
                                    f"expected {expected[:2]} (velocities, surfaces)")
        flexible = doc.get("flexible", False)
        if not isinstance(flexible, bool):
            raise ScheduleFileError(f"{path}: field 'flexible' must be true or false")
        weights = {name: reader.number(name) for name in ("rho", "gamma", "beta", "tau_n")}
        for name, value in weights.items():
            if value < 0.0 or (value == 0.0 and name in ("rho", "tau_n")):
                raise ScheduleFileError(f"{path}: field {name!r} must be "
                                        f"{'> 0' if name in ('rho', 'tau_n') else '>= 0'}, "
                                        f"got {value!r}")
        for name in ("z_t_dot_weight", "z_t_weight"):
            # Optional: files written before the elastic weights existed have none (0).
            value = reader.number(name) if name in doc else 0.0
            if value < 0.0:
                raise ScheduleFileError(f"{path}: field {name!r} must be >= 0, got {value!r}")
            weights[name] = value
        return cls(velocities=v, G_y=G_y, G_thetac=G_c, surfaces=surfaces, outputs=outputs,
                   flexible=flexible, **weights)


class _Fields:
    """Typed access to the fields of a loaded JSON document, with file-and-field errors."""

    def __init__(self, path: Path, doc: dict):
        self.path, self.doc = path, doc

    def _get(self, name: str):
        if name not in self.doc:
            raise ScheduleFileError(f"{self.path}: missing field {name!r}")
        return self.doc[name]

    def number(self, name: str) -> float:
        value = self._get(name)
        if isinstance(value, bool) or not isinstance(value, int | float) \
                or not math.isfinite(value):
            raise ScheduleFileError(f"{self.path}: field {name!r} must be a finite number, "
                                    f"got {value!r}")
        return float(value)

    def names(self, name: str) -> tuple[str, ...]:
        value = self._get(name)
        if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
            raise ScheduleFileError(f"{self.path}: field {name!r} must be a list of strings")
        return tuple(value)

    def array(self, name: str, ndim: int) -> np.ndarray:
        value = self._get(name)
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ScheduleFileError(f"{self.path}: field {name!r} must be a regular "
                                    f"{ndim}-D array of numbers") from None
        if arr.ndim != ndim or not _all_numbers(value) or not np.all(np.isfinite(arr)):
            raise ScheduleFileError(f"{self.path}: field {name!r} must be a regular "
                                    f"{ndim}-D array of finite numbers")
        return arr


def _all_numbers(value) -> bool:
    if isinstance(value, list):
        return all(_all_numbers(v) for v in value)
    return isinstance(value, int | float) and not isinstance(value, bool)


def _grid(velocities) -> np.ndarray:
    v = np.asarray(velocities, dtype=float)
    if v.ndim != 1 or len(v) < 2 or np.any(np.diff(v) <= 0):
        raise ValueError("velocities must be a strictly increasing 1-D grid of >= 2 points")
    return v


def synthesize_schedule(velocities, *, rho: float = 25.0, gamma: float = 0.0, beta: float = 1.0,
                        tau_n: float | None = None, flexible: bool = False,
                        z_t_dot_weight: float = 0.0, z_t_weight: float = 0.0) -> GainSchedule:
    """Designs and their output-feedback laws (Eq. 8) at every velocity (ft/s), all at once.

    ``flexible=False``: rigid model, outputs (u0, n_z, theta, q). ``flexible=True``: the
    flexible model with the first bending mode, outputs FLEXIBLE_OUTPUTS. ``tau_n`` None: the
    fitted stick time constant. ``z_t_dot_weight``, ``z_t_weight``: elastic weights of the
    cost (fsw_sas.synthesis; flexible model only; 0 = the paper's designs). Raises
    SynthesisError if some grid point has no stabilizing design.
    """
    v = _grid(velocities)
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    check_scalars(rho, tau_n)
    surfaces = cost_surfaces(gamma, beta)
    # The model's outputs are exactly MEASUREMENTS (rigid) or FLEXIBLE_OUTPUTS (flexible).
    outputs = FLEXIBLE_OUTPUTS if flexible else MEASUREMENTS
    elastic = elastic_cost(state_names(("bending",) if flexible else ()), z_t_dot_weight,
                           z_t_weight)
    A, B, C, D = linearize_batch(v, flexible=flexible)
    cols = indices(SURFACES, surfaces, "surface")
    weights = np.array([gamma if s == "flaperon" else beta for s in surfaces])
    A_aug, B_aug, Q, R = augmented_problem(A, B[:, :, cols], MEASUREMENTS.index("q"), tau_n,
                                           weights, rho, elastic)
    try:
        X = care_batch(A_aug, B_aug, Q, R)
    except RiccatiError as err:
        raise SynthesisError(f"Riccati equation not solvable: {err}") from None
    G = -np.linalg.solve(R, np.swapaxes(B_aug, 1, 2) @ X)
    n = A.shape[-1]
    G_y, G_c = output_gains(G[:, :, :n], G[:, :, n], C, D[:, :, cols])
    return GainSchedule(velocities=v, G_y=G_y, G_thetac=G_c, surfaces=surfaces,
                        outputs=outputs, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n,
                        flexible=flexible, z_t_dot_weight=z_t_dot_weight,
                        z_t_weight=z_t_weight)


def synthesize_schedule_scipy(velocities, *, rho: float = 25.0, gamma: float = 0.0,
                              beta: float = 1.0, tau_n: float | None = None,
                              flexible: bool = False, z_t_dot_weight: float = 0.0,
                              z_t_weight: float = 0.0) -> GainSchedule:
    """The same schedule as ``synthesize_schedule``, one velocity at a time (reference)."""
    v = _grid(velocities)
    if tau_n is None:
        tau_n = load_parameters().stick_time_constant
    outputs = FLEXIBLE_OUTPUTS if flexible else MEASUREMENTS
    laws = []
    for velocity in v:
        plant = linearize(float(velocity), flexible=flexible)
        design = synthesize(plant, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n,
                            velocity=float(velocity), z_t_dot_weight=z_t_dot_weight,
                            z_t_weight=z_t_weight)
        laws.append(output_feedback_law(design, plant, outputs))
    return GainSchedule(
        velocities=v, G_y=np.array([law.G_y for law in laws]),
        G_thetac=np.array([law.G_thetac for law in laws]), surfaces=laws[0].surfaces,
        outputs=outputs, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n, flexible=flexible,
        z_t_dot_weight=z_t_dot_weight, z_t_weight=z_t_weight)
