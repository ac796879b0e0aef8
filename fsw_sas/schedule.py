"""Gain schedule: output-feedback gains synthesized over a velocity grid, interpolated.

Each grid point holds the paper's output-feedback law designed on the rigid model at that
velocity (Eq. 8), or, for a flexible design, the state-feedback gains of the flexible model.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsw_plant.model import MEASUREMENTS, linearize
from fsw_sas.implementation import OutputFeedbackLaw, output_feedback_law
from fsw_sas.synthesis import synthesize


@dataclass(frozen=True)
class GainSchedule:
    """Output-feedback gains G_y (N, m, p) and G_thetac (N, m) at ``velocities`` (ft/s)."""

    velocities: np.ndarray
    G_y: np.ndarray
    G_thetac: np.ndarray
    surfaces: tuple[str, ...]
    outputs: tuple[str, ...]
    rho: float
    gamma: float
    beta: float
    tau_n: float

    def law(self, velocity: float) -> OutputFeedbackLaw:
        """The law at ``velocity`` ft/s, linearly interpolated between grid points."""
        v = self.velocities
        if not v[0] <= velocity <= v[-1]:
            raise ValueError(
                f"velocity {velocity:g} ft/s is outside the schedule [{v[0]:g}, {v[-1]:g}]")
        k = int(np.clip(np.searchsorted(v, velocity) - 1, 0, len(v) - 2))
        w = (velocity - v[k]) / (v[k + 1] - v[k])
        G_y = (1.0 - w) * self.G_y[k] + w * self.G_y[k + 1]
        G_c = (1.0 - w) * self.G_thetac[k] + w * self.G_thetac[k + 1]
        return OutputFeedbackLaw(G_y=G_y, G_thetac=G_c, surfaces=self.surfaces,
                                 outputs=self.outputs)

    def save(self, path: str | Path) -> None:
        doc = {
            "velocities_ft_s": self.velocities.tolist(),
            "surfaces": list(self.surfaces), "outputs": list(self.outputs),
            "rho": self.rho, "gamma": self.gamma, "beta": self.beta, "tau_n": self.tau_n,
            "G_y": self.G_y.tolist(), "G_thetac": self.G_thetac.tolist(),
        }
        Path(path).write_text(json.dumps(doc, indent=1) + "\n")


def synthesize_schedule(velocities, *, rho: float = 25.0, gamma: float = 0.0, beta: float = 1.0,
                        tau_n: float = 0.2) -> GainSchedule:
    """Rigid-model designs and their output-feedback laws (Eq. 8) at each velocity."""
    v = np.asarray(velocities, dtype=float)
    if v.ndim != 1 or len(v) < 2 or np.any(np.diff(v) <= 0):
        raise ValueError("velocities must be a strictly increasing 1-D grid of >= 2 points")
    laws = []
    for velocity in v:
        plant = linearize(float(velocity), flexible=False)
        design = synthesize(plant, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n,
                            velocity=float(velocity))
        laws.append(output_feedback_law(design, plant))
    return GainSchedule(
        velocities=v, G_y=np.array([law.G_y for law in laws]),
        G_thetac=np.array([law.G_thetac for law in laws]), surfaces=laws[0].surfaces,
        outputs=MEASUREMENTS, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n)
