"""The aircraft with its servos and sensors sampled at dt: the stepping rule of a hardware flight.

The augmented model (fsw_plant.hardware.augmented) advances exactly over each plant step
(zero-order hold of the servo commands and the gust over [t_k, t_k+1)):

    z_{k+1} = Ad z_k + Bd (c_k, w_k),   [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt).

The flight computer (fsw_plant.hardware.computer) reads the sensors at its frame instants,
k a multiple of N:

    y_k = C z_k + D_w w_{k-1} + bias + noise_k

(C the measurement rows; only an unfiltered measurement keeps a gust feedthrough, from the
gust still held from the previous step; noise_k as fsw_plant.hardware.sensors draws it for
reading k). A command given at step k (``command``) reaches the servos at step k + L and is
held there until the next one arrives; before the first one the servos hold zero. Each step
the held command passes each servo's travel and rate limits (fsw_plant.hardware.servo:
``ServoStep``) and becomes c_k. A next state beyond the departure bounds (or non-finite)
stops the integration, as in fsw_plant.sampled_plant, and never becomes the state.

With a velocity profile the model is frozen-coefficient: step k flies the model at V(t_k),
interpolated linearly on a grid of ``PROFILE_GRID_FT_S`` as fsw_plant.sampled_plant does.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from fsw_plant.aircraft import Aircraft
from fsw_plant.envelope import DepartureBounds, departure
from fsw_plant.hardware.augmented import hardware_model
from fsw_plant.hardware.profiles import HardwareProfile
from fsw_plant.hardware.sensors import SensorNoise
from fsw_plant.hardware.servo import ServoStep
from fsw_plant.model import SURFACES
from fsw_plant.parameters import ModelParameters
from fsw_plant.sampled_plant import PROFILE_GRID_FT_S, ModelGrid, StepOutcome, discretize
from fsw_plant.velocity_profile import VelocityProfile


class HardwarePlant:
    """The augmented aircraft at one velocity (or along ``profile``), sampled at ``dt`` s.

    ``z`` (``states`` order), the step counter ``k``, the gust held from the last step and the
    commands on their way change only through ``step`` and ``command``. ``x0``: the aircraft's
    initial state (its states only; servos and filters start at rest at zero, or ``z0`` the
    whole augmented state). ``seed``: the sensor noise's (fsw_plant.hardware.sensors).
    """

    def __init__(self, velocity_ft_s: float, dt: float, hardware: HardwareProfile, *,
                 flexible: bool = True, x0: np.ndarray | None = None,
                 z0: np.ndarray | None = None, bounds: DepartureBounds | None = None,
                 seed: int = 0, aircraft: Aircraft | None = None,
                 parameters: ModelParameters | None = None,
                 profile: VelocityProfile | None = None) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
        self.dt, self.hardware, self.profile, self.seed = dt, hardware, profile, int(seed)
        self.flexible = flexible
        self.frame_steps = hardware.computer.frame_steps(dt)
        self.delay_steps = hardware.computer.delay_steps(dt)
        kwargs = {"flexible": flexible, "aircraft": aircraft, "parameters": parameters}
        self._model_kwargs = kwargs
        start = velocity_ft_s if profile is None else profile.velocity(0.0)
        model = hardware_model([start], hardware, **kwargs)
        self.states, self.outputs = model.states, model.outputs
        self.aircraft_states, self.measurements = model.aircraft_states, model.measurements
        self._p = len(model.measurements)
        self._servo_slices = []
        i = model.servo_slice.start
        for s in SURFACES:
            order = hardware.servos[s].order
            self._servo_slices.append(slice(i, i + order))
            i += order
        self._servo_steps = [ServoStep(hardware.servos[s], dt) for s in SURFACES]
        self._noise = SensorNoise([hardware.sensor(y) for y in model.measurements], seed)
        self._grid = None
        if profile is not None:
            low, high = profile.bounds
            count = max(2, int(np.ceil((high - low) / PROFILE_GRID_FT_S)) + 1)
            grid = hardware_model(low + PROFILE_GRID_FT_S * np.arange(count), hardware,
                                  **kwargs)
            Ad, Bd = discretize(grid.A, grid.B, dt)
            self._grid = ModelGrid(grid.velocities, Ad, Bd, grid.C, grid.D)
        self.velocity_ft_s = float(start)
        Ad, Bd = discretize(model.A, model.B, dt)
        self.Ad, self.Bd, self.C, self.D = Ad[0], Bd[0], model.C[0], model.D[0]
        if self._grid is not None:
            self.Ad, self.Bd, self.C, self.D = self._grid.at(self.velocity_ft_s)
        n = len(self.states)
        if z0 is not None:
            z = np.asarray(z0, dtype=float)
        else:
            z = np.zeros(n)
            if x0 is not None:
                x = np.asarray(x0, dtype=float)
                if x.shape != (len(self.aircraft_states),):
                    raise ValueError(f"initial_state needs {len(self.aircraft_states)} finite "
                                     f"values ({', '.join(self.aircraft_states)})")
                z[:len(x)] = x
        if z.shape != (n,) or not np.all(np.isfinite(z)):
            raise ValueError(f"the augmented initial state needs {n} finite values")
        self.z = z.copy()
        self.k = 0
        self.gust_held = 0.0
        self.held = np.zeros(len(SURFACES))
        self._pending: deque[tuple[int, np.ndarray]] = deque()
        self.bounds = bounds or DepartureBounds()

    @property
    def x(self) -> np.ndarray:
        """The aircraft's state (``aircraft_states``), paper's units."""
        return self.z[:len(self.aircraft_states)]

    def surfaces(self) -> np.ndarray:
        """The surface positions now, rad (``SURFACES`` order)."""
        return np.array([self.z[s.start] for s in self._servo_slices])

    def relinearize(self, velocity_ft_s: float) -> None:
        """The augmented model at ``velocity_ft_s`` (ft/s) from the next step on; the state,
        the commands on their way and the step counter are kept (not with a velocity
        profile, which sets the airspeed)."""
        if self.profile is not None:
            raise ValueError("the airspeed follows the velocity profile")
        model = hardware_model([velocity_ft_s], self.hardware, **self._model_kwargs)
        Ad, Bd = discretize(model.A, model.B, self.dt)
        self.Ad, self.Bd, self.C, self.D = Ad[0], Bd[0], model.C[0], model.D[0]
        self.velocity_ft_s = float(velocity_ft_s)

    def commanded(self) -> np.ndarray:
        """The last command given (rad, ``SURFACES`` order): the one the servos will hold
        once the commands on their way have arrived (zeros before the first)."""
        return (self._pending[-1][1] if self._pending else self.held).copy()

    def frame_now(self) -> bool:
        """Whether the flight computer reads the sensors at this step."""
        return self.k % self.frame_steps == 0

    def measure(self) -> np.ndarray:
        """The measurements the computer reads at this step (``measurements`` order)."""
        y = self.C[:self._p] @ self.z + self.D[:self._p, 2] * self.gust_held
        return y + self._noise.at(self.k)

    def command(self, surfaces: np.ndarray) -> None:
        """The computer's command (rad, ``SURFACES`` order) read at this step: it reaches the
        servos at step k + L."""
        self._pending.append((self.k + self.delay_steps, np.array(surfaces, dtype=float)))

    def step(self, gust_ft_s: float) -> StepOutcome:
        """Advance to k + 1 with ``gust_ft_s`` held over the step, unless the state departs."""
        while self._pending and self._pending[0][0] <= self.k:
            self.held = self._pending.popleft()[1]
        v = np.empty(len(SURFACES) + 1)
        position_limited = rate_limited = False
        for j, (rule, sl) in enumerate(zip(self._servo_steps, self._servo_slices,
                                           strict=True)):
            v[j], p_lim, r_lim = rule.command(float(self.held[j]), self.z[sl])
            position_limited |= p_lim
            rate_limited |= r_lim
        v[-1] = gust_ft_s
        z_next = self.Ad @ self.z + self.Bd @ v
        reason = departure(self.states, z_next, self.bounds)
        if reason is not None:
            return StepOutcome(reason, position_limited, rate_limited)
        self.z = z_next
        self.gust_held = float(gust_ft_s)
        self.k += 1
        if self._grid is not None:
            velocity = self.profile.velocity(self.k * self.dt)
            if velocity != self.velocity_ft_s:
                self.velocity_ft_s = velocity
                self.Ad, self.Bd, self.C, self.D = self._grid.at(velocity)
        return StepOutcome("", position_limited, rate_limited)
