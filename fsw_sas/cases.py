"""The designs analysed across the envelope, as stacked arrays over velocity.

A case is a design (the model it is synthesized on, its surfaces and cost weights) flown
through output feedback on an aircraft (rigid or flexible):

- ``rigid/rigid``: the paper's rigid canard design (Table 3) on the rigid aircraft;
- ``rigid``: the same law on the flexible aircraft (Table 4, Fig. 6);
- ``canard``, ``flaperon``, ``both``: Table 5's flexible designs (Fig. 11, 14, 15).

A rigid design is flown through y = (u0, n_z, theta, q), a flexible one through all six
outputs (C square, Eq. 8). Gains are **fixed** (designed once at ``design_velocity``, with the
design model's surface feedthrough D_m there) or **scheduled** (``design_velocity=None``:
re-synthesized at every velocity, D_m at that velocity; or, with ``schedule_grid``,
interpolated linearly between designs on that grid as the gain scheduler does). Arrays carry
the names (surfaces, outputs, states) beside them; the law is u = G_y y + G_thetac theta_c
(paper's sign, paper's units).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fsw_plant.model import MEASUREMENTS, linearize, linearize_batch, state_names
from fsw_plant.paper import DESIGN_VELOCITY, DESIGN_WEIGHTS, RHO
from fsw_sas.implementation import output_feedback_law
from fsw_sas.margins import Margins, Sampling, loop_margins
from fsw_sas.schedule import FLEXIBLE_OUTPUTS, synthesize_schedule
from fsw_sas.synthesis import cost_surfaces, synthesize


@dataclass(frozen=True)
class DesignCase:
    """A design flown on an aircraft; weights as in fsw_sas.synthesis.synthesize."""

    name: str
    label: str
    design_flexible: bool
    plant_flexible: bool
    gamma: float
    beta: float
    z_t_dot_weight: float = 0.0
    z_t_weight: float = 0.0
    rho: float = RHO

    @property
    def surfaces(self) -> tuple[str, ...]:
        return cost_surfaces(self.gamma, self.beta)

    @property
    def outputs(self) -> tuple[str, ...]:
        return FLEXIBLE_OUTPUTS if self.design_flexible else MEASUREMENTS

    @property
    def design_states(self) -> tuple[str, ...]:
        return state_names(("bending",) if self.design_flexible else ())

    @property
    def plant_states(self) -> tuple[str, ...]:
        return state_names(("bending",) if self.plant_flexible else ())

    def weighted(self, z_t_dot_weight: float, z_t_weight: float = 0.0) -> DesignCase:
        """The same case with elastic weights in the cost (flexible designs only)."""
        tag = f"{self.name}+w{z_t_dot_weight:g}" + (f"/{z_t_weight:g}" if z_t_weight else "")
        return replace(self, name=tag, label=f"{self.label}, Z_T_dot weight {z_t_dot_weight:g}",
                       z_t_dot_weight=z_t_dot_weight, z_t_weight=z_t_weight)

    def synthesis_weights(self) -> dict[str, float]:
        return {"rho": self.rho, "gamma": self.gamma, "beta": self.beta,
                "z_t_dot_weight": self.z_t_dot_weight, "z_t_weight": self.z_t_weight}


def _table5(name: str) -> DesignCase:
    gamma, beta = DESIGN_WEIGHTS[name]
    return DesignCase(name, f"{name} (Table 5)", True, True, gamma, beta)


CASES: dict[str, DesignCase] = {
    "rigid/rigid": DesignCase("rigid/rigid", "rigid design, rigid aircraft", False, False,
                              0.0, 1.0),
    "rigid": DesignCase("rigid", "rigid design, flexible aircraft", False, True, 0.0, 1.0),
    **{name: _table5(name) for name in DESIGN_WEIGHTS},
}


@dataclass(frozen=True)
class LoopArrays:
    """A case at N velocities (ft/s): the plant flown and the law, stacked.

    A (N, n, n), B (N, n, m) surface columns, C (N, p, n) and D (N, p, m) the measured rows;
    B_gust (N, n), D_gust (N, p); G_y (N, m, p), G_thetac (N, m) and the design model's
    feedthrough D_m (N, p, m) the sampled law compensates.
    """

    case: DesignCase
    velocities: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    B_gust: np.ndarray
    D_gust: np.ndarray
    G_y: np.ndarray
    G_thetac: np.ndarray
    D_m: np.ndarray

    @property
    def state_gains(self) -> np.ndarray:
        """Continuous law on the state, u = K_x x (Eqs. 9/12): (I - G_y D)^-1 G_y C."""
        eye = np.eye(self.B.shape[-1])
        return np.linalg.solve(eye - self.G_y @ self.D, self.G_y @ self.C)

    @property
    def closed_loop(self) -> np.ndarray:
        """Continuous closed-loop matrices A + B K_x, (N, n, n)."""
        return self.A + self.B @ self.state_gains

    @property
    def sampled_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_y, K_u) of the graph's sampled law: (I - G_y D_m)^-1 G_y and -K_y D_m."""
        eye = np.eye(self.B.shape[-1])
        K_y = np.linalg.solve(eye - self.G_y @ self.D_m, self.G_y)
        return K_y, -K_y @ self.D_m


def _design_arrays(case: DesignCase, velocities: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(G_y, G_thetac, D_m) of designs at ``velocities`` (increasing), on the design model."""
    rows = [list(case.outputs).index(y) for y in case.outputs]
    if len(velocities) == 1:
        plant = linearize(float(velocities[0]), flexible=case.design_flexible)
        design = synthesize(plant, velocity=float(velocities[0]), **case.synthesis_weights())
        law = output_feedback_law(design, plant, case.outputs)
        G_y, G_c = law.G_y[None], np.asarray(law.G_thetac)[None]
    else:
        schedule = synthesize_schedule(velocities, flexible=case.design_flexible,
                                       **case.synthesis_weights())
        G_y, G_c = schedule.G_y, schedule.G_thetac
    _, _, _, D = linearize_batch(velocities, flexible=case.design_flexible)
    cols = [("flaperon", "canard").index(s) for s in case.surfaces]
    return G_y, G_c, D[:, rows][:, :, cols]


def law_arrays(case: DesignCase, velocities, design_velocity: float | None = DESIGN_VELOCITY,
               schedule_grid=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(G_y (N, m, p), G_thetac (N, m), D_m (N, p, m)) flown at ``velocities`` ft/s.

    ``design_velocity`` ft/s: fixed gains designed there. None: scheduled, re-synthesized at
    each velocity, or interpolated between the designs at ``schedule_grid`` (ft/s, which
    must cover the velocities); D_m is then the design model's at each velocity, as the
    gain scheduler pushes it.
    """
    v = np.atleast_1d(np.asarray(velocities, dtype=float))
    if design_velocity is not None:
        G_y, G_c, D_m = _design_arrays(case, np.array([float(design_velocity)]))
        N = len(v)
        return (np.repeat(G_y, N, axis=0), np.repeat(G_c, N, axis=0),
                np.repeat(D_m, N, axis=0))
    if schedule_grid is None:
        return _design_arrays(case, v)
    grid = np.asarray(schedule_grid, dtype=float)
    if v.min() < grid[0] or v.max() > grid[-1]:
        raise ValueError(f"velocities {v.min():g}..{v.max():g} ft/s are outside the schedule "
                         f"grid [{grid[0]:g}, {grid[-1]:g}]")
    G_y, G_c, _ = _design_arrays(case, grid)
    k = np.clip(np.searchsorted(grid, v) - 1, 0, len(grid) - 2)
    w = ((v - grid[k]) / (grid[k + 1] - grid[k]))
    G_y = (1.0 - w)[:, None, None] * G_y[k] + w[:, None, None] * G_y[k + 1]
    G_c = (1.0 - w)[:, None] * G_c[k] + w[:, None] * G_c[k + 1]
    _, _, _, D = linearize_batch(v, flexible=case.design_flexible)
    cols = [("flaperon", "canard").index(s) for s in case.surfaces]
    return G_y, G_c, D[:, :len(case.outputs)][:, :, cols]


def loop_arrays(case: DesignCase, velocities, design_velocity: float | None = DESIGN_VELOCITY,
                schedule_grid=None, law: tuple[np.ndarray, ...] | None = None) -> LoopArrays:
    """The case flown at ``velocities`` ft/s (see ``law_arrays`` for the gains; ``law``: the
    (G_y, G_thetac, D_m) of ``law_arrays`` already computed, for one velocity or each)."""
    v = np.atleast_1d(np.asarray(velocities, dtype=float))
    if law is None:
        law = law_arrays(case, v, design_velocity, schedule_grid)
    G_y, G_c, D_m = (np.broadcast_to(x, (len(v), *np.shape(x)[1:])) for x in law)
    A, B, C, D = linearize_batch(v, flexible=case.plant_flexible)
    outputs = (*MEASUREMENTS, *case.plant_states[len(MEASUREMENTS):])
    rows = [outputs.index(y) for y in case.outputs]
    cols = [("flaperon", "canard").index(s) for s in case.surfaces]
    return LoopArrays(case=case, velocities=v, A=A, B=B[:, :, cols], C=C[:, rows],
                      D=D[:, rows][:, :, cols], B_gust=B[:, :, 2], D_gust=D[:, rows, 2],
                      G_y=G_y, G_thetac=G_c, D_m=D_m)


def case_margins(case: DesignCase, velocities, design_velocity: float | None = DESIGN_VELOCITY,
                 *, dt: float | None = None, delay: float = 0.0, schedule_grid=None,
                 omega: np.ndarray | None = None) -> Margins:
    """Margins at the actuator inputs of ``case`` at ``velocities`` (fsw_sas.margins):
    continuous (``dt`` None) or the graph's sampled law at ``dt`` s, input delay ``delay`` s."""
    arrays = loop_arrays(case, velocities, design_velocity, schedule_grid)
    return arrays_margins(arrays, dt=dt, delay=delay, omega=omega)


def arrays_margins(arrays: LoopArrays, *, dt: float | None = None, delay: float = 0.0,
                   omega: np.ndarray | None = None) -> Margins:
    """``case_margins`` for arrays already built."""
    return loop_margins(arrays.A, arrays.B, arrays.C, arrays.D, arrays.G_y,
                        surfaces=arrays.case.surfaces, feedthrough=arrays.D_m,
                        sampling=Sampling(dt, delay), omega=omega)
