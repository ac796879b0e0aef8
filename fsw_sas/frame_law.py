"""The flight computer's law on hardware: measurements in, servo commands out, once a frame.

On a profile with servos (fsw_plant.hardware) the sensors see the surfaces, which are servo
states, and never the command: there is no algebraic loop to solve. A frame law is

    u_j = K_y y_j + K_s s_j + K_c theta_c,j,      s_{j+1} = A_s s_j + B_s u_j,

read at the frame instants t_j (y_j the measurements in ``measurements`` order, the paper's
units; theta_c rad/s; u_j rad on ``surfaces``), with ``s`` the computer's own state: its
model of its hardware, driven by its own commands only (never by a measurement), so that it
is known exactly in the linear loop. Two families:

- ``literal``: the paper's law as printed, u = G_y y + G_thetac theta_c (no state). n_z sees
  the surfaces directly (D_s != 0), so G_y D_s closes a loop through the servos at high
  frequency; where eig(G_y D_s) > 1 (Table 5's canard and combined designs) that loop is
  unstable with any finite servo bandwidth.
- ``compensated``: the graph's feedthrough compensation (fsw_sas.control_law) with what the
  commands add to the measurements taken from the computer's model of its servos instead of
  its last command: u_j = K_y (y_j - y_hat_j) + K_c theta_c,j with the law's K_y =
  (I - G_y D_m)^-1 G_y and y_hat the feedthrough D_m of the modelled surfaces passed through
  each measurement's sensor filter; without filters that is ``ControlLaw.command(y,
  delta_hat, theta_c)``. With the model exact, y - y_hat is the aircraft's own part of the
  readings and the loop is the continuous law's state feedback seen through the servos (and
  the filters' lag). ``surface_model`` builds that model: s_j = (servo states at t_j, the
  surfaces as each distinct sensor filter passes them, the commands still on their way
  u_{j-1}, .., u_{j-h}),
  advanced over one frame with the computer's delay (fsw_plant.hardware.computer) exactly
  as the plant applies it. It is linear: where a servo saturates, model and surface part.

Designs synthesized on the hardware (fsw_sas.hardware_design) are frame laws too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.hardware.profiles import HardwareProfile
from fsw_plant.hardware.servo import servo_blocks
from fsw_plant.sampled_plant import discretize
from fsw_sas.control_law import ControlLaw


@dataclass(frozen=True)
class SurfaceModel:
    """The computer's model of what its own commands do, over one frame: s' = A s + B u.

    ``surfaces`` = C_delta s are the surface positions it expects (rad) and ``readings`` =
    C_y s what its commands add to its measurements through the surface feedthrough D_m
    (passed through each measurement's sensor filter, as the sensors pass the real one).
    ``states`` name s: each surface's servo states, each surface through each distinct
    sensor filter (``<surface>_filter<g>[_rate]``), then ``<surface>_command_<i>`` for the
    command issued i frames ago that has not acted fully yet (i = 1..h). A and B depend on
    the profile alone; the feedthrough D_m is in C_y only."""

    A: np.ndarray
    B: np.ndarray
    C_delta: np.ndarray
    C_y: np.ndarray
    states: tuple[str, ...]


def _zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """fsw_plant.sampled_plant.discretize, with the identity hold of a zero interval."""
    if h == 0.0:
        return np.eye(len(A)), np.zeros(B.shape)
    return discretize(A, B, h)


def _commanded(profile: HardwareProfile, surfaces: tuple[str, ...],
               measurements: tuple[str, ...], feedthrough: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """(A_c, B_c, C_y, C_v, names): the servos of ``surfaces`` and each surface through each
    distinct sensor filter, driven by the commands; C_y the feedthrough D_m of the modelled
    surfaces as each measurement's sensor passes it, C_v the positions of the servo states."""
    servos = servo_blocks([profile.servos[s] for s in surfaces], surfaces)
    A_v, C_v, names = servos.A, servos.C, list(servos.states)
    m, k = len(surfaces), len(A_v)
    D_m = np.zeros((len(measurements), m)) if feedthrough is None else np.asarray(feedthrough)
    sensors = [profile.sensor(y) for y in measurements]
    filters = list(dict.fromkeys(sn for sn in sensors if sn.order))
    nf = m * sum(f.order for f in filters)
    A_c = np.zeros((k + nf, k + nf))
    A_c[:k, :k] = A_v
    C_y = np.zeros((len(measurements), k + nf))
    first = {}                                   # filter -> state of its first surface
    i = k
    for g, filt in enumerate(filters):
        a, b = filt.matrices()
        first[filt] = i
        for j, surface in enumerate(surfaces):
            A_c[i:i + filt.order, i:i + filt.order] = a
            A_c[i:i + filt.order, :k] = np.outer(b, C_v[j])
            names += [f"{surface}_filter{g}", f"{surface}_filter{g}_rate"][:filt.order]
            i += filt.order
    for row, sn in enumerate(sensors):
        if sn.order:
            C_y[row, [first[sn] + sn.order * j for j in range(m)]] = D_m[row]
        else:
            C_y[row, :k] = D_m[row] @ C_v
    B_c = np.zeros((k + nf, m))
    B_c[:k] = servos.B
    return A_c, B_c, C_y, C_v, names


def surface_model(profile: HardwareProfile, surfaces: tuple[str, ...], dt: float,
                  measurements: tuple[str, ...] = (), feedthrough: np.ndarray | None = None
                  ) -> SurfaceModel:
    """The servos of ``surfaces``, the feedthrough D_m (``measurements`` x surfaces) through the
    sensor filters, and the computer's delay, at plant steps of ``dt`` s.

    A filter is linear, so it passes D_m delta as D_m times the filtered surfaces: the model
    filters each surface once per distinct filter among the measurements (states
    ``<surface>_filter<g>[_rate]``), and only its readings row C_y holds D_m. Over
    [t_j, t_j+1) the servos hold u_{j-d-1} until t_j + eps and u_{j-d} after it (delay =
    d frames + eps): w_{j+1} = Phi w_j + G0 u_{j-d} + G1 u_{j-d-1} for the servo and filter
    states w."""
    A_c, B_c, C_y, C_v, names = _commanded(profile, surfaces, measurements, feedthrough)
    m, w = len(surfaces), len(A_c)
    frame = profile.computer.frame(dt)
    d, eps = profile.computer.split(dt)
    h = d + (1 if eps > 0.0 else 0)
    head, G0 = _zoh(A_c, B_c, frame - eps)
    G1 = head @ _zoh(A_c, B_c, eps)[1]
    Phi = _zoh(A_c, B_c, frame)[0]
    r = w + m * h
    A, B = np.zeros((r, r)), np.zeros((r, m))
    A[:w, :w] = Phi

    def hist(i: int) -> slice:          # u_{j-i} among the states, i = 1..h
        return slice(w + m * (i - 1), w + m * i)
    if d == 0:
        B[:w] += G0
    else:
        A[:w, hist(d)] += G0
    if eps > 0.0:
        A[:w, hist(d + 1)] += G1
    if h:
        B[hist(1)] = np.eye(m)
        for i in range(2, h + 1):
            A[hist(i), hist(i - 1)] = np.eye(m)
    C_delta = np.zeros((m, r))
    C_delta[:, :C_v.shape[1]] = C_v
    C_y = np.hstack([C_y, np.zeros((len(measurements), m * h))])
    names += [f"{s}_command_{i}" for i in range(1, h + 1) for s in surfaces]
    return SurfaceModel(A, B, C_delta, C_y, tuple(names))


@dataclass(frozen=True)
class FrameLaw:
    """u = K_y y + K_s s + K_c theta_c, s' = A_s s + B_s u (module doc); K_y (m, p), K_s (m,
    r), K_c (m,), A_s (r, r), B_s (r, m); ``state_labels`` name s."""

    surfaces: tuple[str, ...]
    measurements: tuple[str, ...]
    K_y: np.ndarray
    K_s: np.ndarray
    K_c: np.ndarray
    A_s: np.ndarray
    B_s: np.ndarray
    state_labels: tuple[str, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        m, p = len(self.surfaces), len(self.measurements)
        r = len(self.A_s)
        for name, shape in (("K_y", (m, p)), ("K_s", (m, r)), ("K_c", (m,)), ("A_s", (r, r)),
                            ("B_s", (r, m))):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise ValueError(f"frame law {name} must be finite of shape {shape}, got "
                                 f"{value.shape}")
            object.__setattr__(self, name, value)

    @property
    def initial_state(self) -> np.ndarray:
        """s_0: the servos at rest at zero, no command on its way."""
        return np.zeros(len(self.A_s))

    def command(self, y: np.ndarray, s: np.ndarray, theta_c: float) -> np.ndarray:
        """u_j (rad) from y_j (``measurements`` order), the state s_j and theta_c (rad/s)."""
        return self.K_y @ y + self.K_s @ s + self.K_c * theta_c

    def advance(self, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """s_{j+1} from s_j and the command u_j just issued."""
        return self.A_s @ s + self.B_s @ u

    def blend(self, other: FrameLaw, fraction: float) -> FrameLaw:
        """(1 - s) self + s other of the gains, s = ``fraction`` clipped to [0, 1]; the names
        and the computer's model (A_s, B_s) must be the same. The description is other's."""
        if (other.surfaces, other.measurements, other.state_labels) != (
                self.surfaces, self.measurements, self.state_labels) or not (
                np.array_equal(other.A_s, self.A_s) and np.array_equal(other.B_s, self.B_s)):
            raise ValueError("cannot blend frame laws with different signals or models")
        s = float(np.clip(fraction, 0.0, 1.0))
        return FrameLaw(self.surfaces, self.measurements,
                        (1.0 - s) * self.K_y + s * other.K_y,
                        (1.0 - s) * self.K_s + s * other.K_s,
                        (1.0 - s) * self.K_c + s * other.K_c, self.A_s, self.B_s,
                        self.state_labels, other.description)

    def parameters(self) -> dict[str, object]:
        """The law as the SAS node's parameters (row-major double arrays, names as string
        arrays): ``gains.surfaces``, ``gains.measurements`` and ``gains.description`` name it,
        ``frame_law.*`` hold its gains and the computer's model (fsw_sas.sas_frame)."""
        flat = [float(v) for v in np.ravel(self.K_y)]
        return {"gains.surfaces": list(self.surfaces),
                "gains.measurements": list(self.measurements), "frame_law.K_y": flat,
                "frame_law.K_c": [float(v) for v in self.K_c],
                "gains.description": self.description,
                "frame_law.states": list(self.state_labels),
                "frame_law.K_s": [float(v) for v in np.ravel(self.K_s)],
                "frame_law.A_s": [float(v) for v in np.ravel(self.A_s)],
                "frame_law.B_s": [float(v) for v in np.ravel(self.B_s)]}

    @classmethod
    def from_parameters(cls, values: dict[str, object]) -> FrameLaw:
        """The law of ``parameters()`` values; ValueError naming the first bad one."""
        surfaces = tuple(values["gains.surfaces"])
        measurements = tuple(values["gains.measurements"])
        states = tuple(values["frame_law.states"])
        m, p, r = len(surfaces), len(measurements), len(states)

        def array(name: str, shape: tuple[int, ...]) -> np.ndarray:
            value = np.asarray(values[name], dtype=float)
            if value.size != int(np.prod(shape)):
                raise ValueError(f"{name} needs {int(np.prod(shape))} values, got {value.size}")
            return value.reshape(shape)
        return cls(surfaces, measurements, array("frame_law.K_y", (m, p)),
                   array("frame_law.K_s", (m, r)), array("frame_law.K_c", (m,)),
                   array("frame_law.A_s", (r, r)), array("frame_law.B_s", (r, m)), states,
                   str(values["gains.description"]))

    @classmethod
    def literal(cls, law: ControlLaw) -> FrameLaw:
        """The paper's law as printed: u = G_y y + G_thetac theta_c (no compensation)."""
        m = len(law.surfaces)
        return cls(law.surfaces, law.measurements, law.G_y, np.zeros((m, 0)), law.G_thetac,
                   np.zeros((0, 0)), np.zeros((0, m)), (),
                   f"{law.description} (as printed)".strip())

    @classmethod
    def compensated(cls, law: ControlLaw, profile: HardwareProfile, dt: float) -> FrameLaw:
        """u = K_y (y - y_hat) + K_c theta_c with y_hat the feedthrough D_m of the computer's
        modelled surfaces, through the sensor filters (module doc); without filters
        ``law.command(y, delta_hat, theta_c)``."""
        model = surface_model(profile, law.surfaces, dt, law.measurements, law.feedthrough)
        return cls(law.surfaces, law.measurements, law.K_y, -law.K_y @ model.C_y, law.K_c,
                   model.A, model.B, model.states,
                   f"{law.description} (servo-model compensation)".strip())
