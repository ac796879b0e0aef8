"""The SAS control law: one type for synthesis, the schedule, the scheduler and the SAS node.

A law is the output-feedback law ``u = G_y y + G_thetac theta_c`` (the paper's sign, u = +G y;
rad of surface per unit of measurement in the paper's units, theta_c in rad/s) on named
measurements and surfaces, with the surface feedthrough ``D_m`` (measurements x surfaces) of
its design model at its design velocity.

Flown at the sampling instants t_k of the graph (fsw_plant.sampled_plant: the plant measures
``y_k = C x_k + D v_{k-1}``, with the surfaces still held from the previous step), the
continuous law is an algebraic loop. Sampled naively (``u_k = G_y y_k``) the feedthrough acts
one sample late and gives the recursion ``u_k = G_y D u_{k-1} + ...``, which diverges at the
Nyquist frequency whenever the spectral radius of ``G_y D`` exceeds 1: about 4 for the paper's
rigid design (n_z sees the canard directly) and about 3 for the flexible design, at any dt.
The law therefore removes the held-surface feedthrough with ``D_m`` and solves the loop for the
new command, ``u_k = G_y (y_k - D_m u_{k-1} + D_m u_k) + G_thetac theta_c``:

    u_k = K_y y_k + K_u u_{k-1} + K_c theta_c,
    K_y = (I - G_y D_m)^-1 G_y,  K_u = -K_y D_m,  K_c = (I - G_y D_m)^-1 G_thetac.

With ``D_m`` equal to the plant's surface feedthrough this is the continuous law exactly at the
sampling instants (the gust feedthrough still acts one sample late); ``D_m = 0`` is the naive
law. Off design the mismatch ``D - D_m`` closes a one-sample loop of gain ``K_y (D - D_m)``.

A law is checked when it is made (names known and distinct, shapes, finite values, a solvable
loop): an invalid law cannot exist. Laws with the same names blend linearly (``blend``), and
travel as the SAS node's ``gains.*`` parameters (``parameters`` / ``from_parameters``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from fsw_plant.model import SURFACES, output_names, state_names

#: Every signal name a gain may refer to (model outputs and states, with elastic modes).
KNOWN_SIGNALS = frozenset(output_names(("bending", "torsion"))) | frozenset(
    state_names(("bending", "torsion")))
KNOWN_SURFACES = frozenset(SURFACES)
#: The SAS node's parameters that hold a law (set them atomically).
GAIN_PARAMETERS = ("gains.surfaces", "gains.measurements", "gains.G_y", "gains.G_thetac",
                   "gains.feedthrough", "gains.description")
#: Largest condition number of I - G_y D_m for which the sampled loop is solved.
MAX_LOOP_CONDITION = 1e12


class LawError(ValueError):
    """Gains that do not make a law: the message says which and why."""


def _array(label: str, values: object, size: int, shape: tuple[int, ...], m: int,
           p: int) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise LawError(f"gains.{label} must be numbers") from None
    if array.size != size:
        raise LawError(f"gains.{label} needs {size} values for {m} surfaces x {p} "
                       f"measurements, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise LawError(f"gains.{label} has non-finite values")
    return array.reshape(shape)


@dataclass(frozen=True)
class ControlLaw:
    """u = G_y y + G_thetac theta_c on ``measurements``, driving ``surfaces``; D_m beside it.

    ``G_y`` (m, p), ``G_thetac`` (m,), ``feedthrough`` D_m (p, m). ``K_y``, ``K_u``, ``K_c``
    are the sampled law's gains (see the module docstring). Raises LawError when invalid.
    """

    surfaces: tuple[str, ...]
    measurements: tuple[str, ...]
    G_y: np.ndarray
    G_thetac: np.ndarray
    feedthrough: np.ndarray
    description: str = ""
    K_y: np.ndarray = field(init=False, repr=False, compare=False)
    K_u: np.ndarray = field(init=False, repr=False, compare=False)
    K_c: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        surfaces, names = tuple(self.surfaces), tuple(self.measurements)
        if not surfaces or not names:
            raise LawError("gains.surfaces and gains.measurements must not be empty")
        unknown = [s for s in surfaces if s not in KNOWN_SURFACES] + [
            y for y in names if y not in KNOWN_SIGNALS]
        if unknown:
            raise LawError(f"unknown names: {', '.join(map(str, unknown))}")
        if len(set(surfaces)) != len(surfaces) or len(set(names)) != len(names):
            raise LawError("duplicate names in gains.surfaces or gains.measurements")
        m, p = len(surfaces), len(names)
        G_y = _array("G_y", self.G_y, m * p, (m, p), m, p)
        G_c = _array("G_thetac", self.G_thetac, m, (m,), m, p)
        D_m = _array("feedthrough", self.feedthrough, p * m, (p, m), m, p)
        loop = np.eye(m) - G_y @ D_m
        if np.linalg.cond(loop) > MAX_LOOP_CONDITION:
            raise LawError("I - G_y D is singular: the sampled algebraic loop has no solution")
        K_y = np.linalg.solve(loop, G_y)
        for name, value in (("surfaces", surfaces), ("measurements", names), ("G_y", G_y),
                            ("G_thetac", G_c), ("feedthrough", D_m), ("K_y", K_y),
                            ("K_u", -K_y @ D_m), ("K_c", np.linalg.solve(loop, G_c)),
                            ("description", str(self.description))):
            object.__setattr__(self, name, value)

    @classmethod
    def naive(cls, surfaces: Sequence[str], measurements: Sequence[str], G_y: np.ndarray,
              G_thetac: np.ndarray, description: str = "") -> ControlLaw:
        """A law without feedthrough compensation (D_m = 0)."""
        D_m = np.zeros((len(measurements), len(surfaces)))
        return cls(tuple(surfaces), tuple(measurements), G_y, G_thetac, D_m, description)

    def command(self, y: np.ndarray, u_prev: np.ndarray, theta_c: float) -> np.ndarray:
        """Surface command u_k (rad) from y_k (``measurements`` order, the paper's units), the
        held u_{k-1} (rad) and theta_c (rad/s)."""
        return self.K_y @ y + self.K_u @ u_prev + self.K_c * theta_c

    def blend(self, other: ControlLaw, fraction: float) -> ControlLaw:
        """(1 - s) self + s other (gains and feedthrough), s = ``fraction`` clipped to [0, 1];
        the names must match. The description is ``other``'s."""
        if other.surfaces != self.surfaces or other.measurements != self.measurements:
            raise LawError("cannot blend laws with different surfaces or measurements")
        s = float(np.clip(fraction, 0.0, 1.0))
        return ControlLaw(self.surfaces, self.measurements,
                          (1.0 - s) * self.G_y + s * other.G_y,
                          (1.0 - s) * self.G_thetac + s * other.G_thetac,
                          (1.0 - s) * self.feedthrough + s * other.feedthrough,
                          other.description)

    def parameters(self) -> dict[str, object]:
        """The SAS node's ``gains.*`` parameter values (row-major double arrays)."""
        return {
            "gains.surfaces": list(self.surfaces),
            "gains.measurements": list(self.measurements),
            "gains.G_y": [float(v) for v in np.ravel(self.G_y)],
            "gains.G_thetac": [float(v) for v in np.ravel(self.G_thetac)],
            "gains.feedthrough": [float(v) for v in np.ravel(self.feedthrough)],
            "gains.description": self.description,
        }

    @classmethod
    def from_parameters(cls, values: Mapping[str, object]) -> ControlLaw:
        """The law of ``gains.*`` values (an empty feedthrough means none); LawError if they
        do not make one."""
        surfaces = tuple(values["gains.surfaces"] or ())
        names = tuple(values["gains.measurements"] or ())
        feedthrough = values["gains.feedthrough"]
        if feedthrough is None or len(feedthrough) == 0:
            feedthrough = np.zeros(len(surfaces) * len(names))
        return cls(surfaces, names, values["gains.G_y"] or [], values["gains.G_thetac"] or [],
                   feedthrough, str(values["gains.description"]))
