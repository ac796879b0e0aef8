"""Many realizations of one flight at once: the graph's sampled loop vectorized over realizations.

``BatchFlight(case).fly(seeds)`` flies one realization per seed of the loop that
``fsw_sas.offline.fly`` flies once: the same ``SampledPlant`` matrices (``Ad``, ``Bd``, ``C``,
``D``, from its velocity grid along a velocity profile), the same ``ControlLaw`` gains
(``K_y``, ``K_u``, ``K_c``) and the same actuator limits and departure bounds, stepped for all
realizations together. Each realization's noise inputs (``NoiseInput``: the Dryden gust, the
stick) are the seeded, exactly sampled linear Gaussian sequences of ``fsw_gust.noise``,
drawn from ``numpy.random.default_rng(seed + seed_offset)`` in the order a single sequence
draws them, so realization b is the single flight of seed b.

The step is one matrix product for the whole batch. Column b of the batch holds realization
b's loop state and this step's exogenous values,

    r_k = [noise draws, noise states | deterministic theta_c and gust, 1 | (commands after
           the limits) | x_k, v_{k-1}, (u_{k-1} of the SAS)],

``v_{k-1}`` the held inputs that move (the gust, the law's and the faulted surfaces; a
surface nobody moves holds its zero and is left out), and every relation of the sampled loop
(fsw_plant.sampled_plant, fsw_sas.control_law) is linear in r_k, so the next loop state and
this step's measured statistics signals are ``M_k r_k`` with one matrix per step (and the
noise states a small second product), composed from the plant's and the law's matrices
whenever they change (a velocity profile: every step). With actuator limits the commands are
computed first (``U_k r_k``), clipped (rate, then position, exactly as
``fsw_plant.actuators.apply_limits``: the same operations on the same numbers) into the row,
and then ``M_k r_k``. The grouping of products differs from the single flight's, so the two
agree to rounding (the tests ask 1e-12 relative), not bit for bit.

Faults (``Fault``): a ``stuck`` surface holds the position it had when it stuck; a ``failed``
surface is driven to ``value`` rad (through the plant's limits when they are on: it gets there
at the rate limit); a ``bias`` adds ``value`` (the measurement's unit) to what the SAS reads.
The SAS keeps its own previous command u_{k-1} (as the SAS node does), which a stuck or failed
surface no longer follows. ``fly_faulted`` is the single-flight definition the batch is
tested against (with no fault it is ``fly``, bit for bit).

Statistics are accumulated per chunk of steps (``chunk`` rows in a preallocated time-major
buffer, read where the steps wrote them), not stored per step: for each realization and
``STATISTIC_SIGNALS`` signal the sum of squares and the peak |value| over the steps from
``statistics_start``, the number of steps
above each requested level, the steps with an actuator limit active, and where and why it
departed (a departed realization stops as ``fly`` stops: its statistics end at the departing
step, and its row flies on as zeros, ignored). Units are the paper's (rad, rad/s, g, ft/s).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from fsw_plant.actuators import ActuatorLimits, apply_limits
from fsw_plant.envelope import DepartureBounds, departure
from fsw_plant.model import INPUTS, SURFACES
from fsw_plant.names import indices
from fsw_plant.sampled_plant import SampledPlant, model_grid
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.control_law import ControlLaw

if TYPE_CHECKING:    # fsw_sas.offline imports python-control: on first use only
    from fsw_sas.offline import SampledResponse

#: The signals of the statistics: the surfaces the plant applied (rad), their rates (rad/s,
#: the change over one step / dt), and the measurements n_z (g), q (rad/s), Z_T (-).
STATISTIC_SIGNALS = ("flaperon", "canard", "flaperon_rate", "canard_rate", "n_z", "q", "Z_T")
FAULT_KINDS = ("stuck", "failed", "bias")
#: Size of the time-major buffer a chunk of steps is flown in (it stays in cache), bytes.
CHUNK_BYTES = 8 << 20
#: Steps of noise drawn per realization and generator call.
DRAW_STEPS = 1024
#: Realizations per block of the transpose of the draws to step-major order.
TRANSPOSE_BLOCK = 256
#: Doubles between one realization's block of draws and the next one's: a row stride of a
#: power of two bytes would map a transpose block's reads onto the same cache sets.
DRAW_PAD = 8
_GUST = INPUTS.index("gust")
_SURFACE_COLUMNS = [INPUTS.index(name) for name in SURFACES]


@dataclass(frozen=True)
class NoiseInput:
    """A seeded linear Gaussian sequence added to one loop input (fsw_gust.noise's model).

    Sample j is ``scale * c @ g_j`` with ``g_0 = initial_factor @ n_init`` and
    ``g_{j+1} = phi @ g_j + noise_factor @ n_j``, the normals n drawn from
    ``default_rng(seed + seed_offset)`` (the initial ones first). ``input`` is 'gust' (ft/s,
    positive up) or 'theta_c' (rad/s); sample j drives step ``start_step + j``, and before
    ``start_step`` the input gets nothing and the sequence does not advance.
    """

    input: str
    phi: np.ndarray
    noise_factor: np.ndarray
    initial_factor: np.ndarray
    c: np.ndarray
    scale: float = 1.0
    seed_offset: int = 0
    start_step: int = 0

    def __post_init__(self) -> None:
        if self.input not in ("gust", "theta_c"):
            raise ValueError(f"a noise input drives 'gust' or 'theta_c', not {self.input!r}")
        q = np.asarray(self.phi).shape[0]
        for name in ("phi", "noise_factor", "initial_factor"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (q, q):
                raise ValueError(f"noise {name} must be {q} x {q}, got {value.shape}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "c", np.asarray(self.c, dtype=float).reshape(q))
        if self.start_step < 0:
            raise ValueError(f"start_step must be >= 0, got {self.start_step}")

    @property
    def order(self) -> int:
        """Number of states of the sequence."""
        return self.phi.shape[0]


@dataclass(frozen=True)
class Fault:
    """A fault from step ``step`` on: ``kind`` 'stuck' or 'failed' (``name`` a surface; a
    failed surface is driven to ``value`` rad) or 'bias' (``name`` a measurement of the law;
    ``value`` in its unit, added to what the SAS reads)."""

    kind: str
    name: str
    step: int
    value: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"fault kind {self.kind!r} is not one of {', '.join(FAULT_KINDS)}")
        if self.kind != "bias" and self.name not in SURFACES:
            raise ValueError(f"a {self.kind} fault needs a surface ({', '.join(SURFACES)}), "
                             f"got {self.name!r}")
        if self.step < 0 or not math.isfinite(self.value):
            raise ValueError(f"fault step must be >= 0 and value finite, got {self.step}, "
                             f"{self.value}")


@dataclass(frozen=True)
class BatchCase:
    """One case of a campaign: the plant (velocity ft/s or ``profile``, flexible or rigid),
    the law, dt (s) and the number of steps, limits (None: off), departure bounds, the noise
    inputs, the deterministic gust (ft/s) and theta_c (rad/s) per step (the same in every
    realization; None: zero), faults, the initial state (None: trim) and the first step of the
    statistics."""

    velocity_ft_s: float
    law: ControlLaw
    dt: float
    n_steps: int
    flexible: bool = True
    profile: VelocityProfile | None = None
    limits: ActuatorLimits | None = None
    bounds: DepartureBounds = field(default_factory=DepartureBounds)
    noise: tuple[NoiseInput, ...] = ()
    gust_ft_s: np.ndarray | None = None
    theta_c: np.ndarray | None = None
    faults: tuple[Fault, ...] = ()
    x0: np.ndarray | None = None
    statistics_start: int = 0

    def plant(self) -> SampledPlant:
        """A fresh ``SampledPlant`` of the case (what ``fly`` flies)."""
        return SampledPlant(self.velocity_ft_s, self.dt, flexible=self.flexible, x0=self.x0,
                            limits=self.limits, bounds=self.bounds, profile=self.profile)


@dataclass
class BatchResult:
    """Per realization (first axis, the order of the seeds): ``sumsq`` and ``peak`` (B, S) of
    the ``signals`` over ``samples`` (B,) steps of the statistics window; ``above`` (B, L):
    steps with |signal| above each of ``levels`` ((signal, level) pairs); ``limited_steps``
    (B,); ``steps`` (B,) the steps flown (the departing one counted); ``departed`` reasons ('' if
    none). ``record`` and ``inputs`` (optional): each realization's ``SampledResponse`` and
    its (gust ft/s, theta_c rad/s) per step."""

    seeds: np.ndarray
    signals: tuple[str, ...]
    sumsq: np.ndarray
    peak: np.ndarray
    samples: np.ndarray
    levels: tuple[tuple[str, float], ...]
    above: np.ndarray
    limited_steps: np.ndarray
    steps: np.ndarray
    departed: list[str]
    record: list[SampledResponse] | None = None
    inputs: list[tuple[np.ndarray, np.ndarray]] | None = None

    def rms(self) -> np.ndarray:
        """RMS of each signal per realization over its statistics window (B, S)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.sqrt(self.sumsq / self.samples[:, None])


def fly_faulted(plant: SampledPlant, law: ControlLaw, gust_ft_s: np.ndarray,
                theta_c: np.ndarray, faults: Sequence[Fault] = ()) -> SampledResponse:
    """``fsw_sas.offline.fly`` with ``faults`` (see the module doc): the SAS's previous
    command is its own (clipped by the plant's limits, as the SAS node clips with ``clip``),
    bias faults change what it reads, stuck and failed surfaces what the plant receives. A
    step counts as limited when a limit clipped a working surface's command or the plant's
    limits clipped a failed surface."""
    from fsw_sas.offline import SampledResponse

    rows = indices(plant.outputs, law.measurements, "output")
    columns = indices(SURFACES, law.surfaces, "surface")
    bias_rows = {f: law.measurements.index(f.name) for f in faults if f.kind == "bias"}
    surface = {f: SURFACES.index(f.name) for f in faults if f.kind != "bias"}

    def faulted(k: int) -> set[int]:
        return {j for f, j in surface.items() if k >= f.step}

    u_prev = plant.held_surfaces()[columns]
    xs, ys, us = [plant.x], [], []
    departed, limited = "", 0
    for k in range(len(theta_c)):
        y = plant.measure()
        y_law = y[rows]
        for fault, row in bias_rows.items():
            if k >= fault.step:
                y_law[row] += fault.value
        command = u = law.command(y_law, u_prev, float(theta_c[k]))
        sas_limited = False
        if plant.limits is not None:
            result = apply_limits(command, u_prev, plant.dt, _limits_of(plant.limits, columns))
            u = result.applied
            working = [j not in faulted(k) for j in columns]
            sas_limited = bool((result.rate_limited | result.position_limited)[working].any())
        held = plant.held_surfaces()
        surfaces = held.copy()
        surfaces[columns] = u
        for fault, j in surface.items():
            if k >= fault.step:
                surfaces[j] = held[j] if fault.kind == "stuck" else fault.value
        ys.append(y)
        us.append(command)
        u_prev = u
        outcome = plant.step(surfaces, float(gust_ft_s[k]))
        limited += sas_limited or outcome.position_limited or outcome.rate_limited
        departed = outcome.departed
        if departed:
            break
        xs.append(plant.x)
    return SampledResponse(t=plant.dt * np.arange(len(xs)), x=np.array(xs), y=np.array(ys),
                           u=np.array(us), departed=departed, limited_steps=limited)


def _limits_of(limits: ActuatorLimits, columns: Sequence[int]) -> ActuatorLimits:
    return ActuatorLimits(limits.position[list(columns)], limits.rate[list(columns)])


class _Layout:
    """Rows of the batch buffer (one column per realization): named blocks. The step's noise
    draws come first, then the noise states (``noise``: draws and states, what advances the
    noise), the deterministic inputs and the clipped commands, the aircraft's and the SAS's
    loop state (x, v_{k-1}, the SAS's u_{k-1}) and last the measured statistics signals
    ``y`` (row k + 1 holds step k's). ``plant``: the rows from the noise states to the loop
    state, everything the loop's relations read; ``state``: the rows a step's product writes
    into the next row (the loop state and ``y``)."""

    def __init__(self, blocks: Sequence[tuple[str, int]]) -> None:
        self.slices: dict[str, slice] = {}
        start = 0
        for name, width in blocks:
            self.slices[name] = slice(start, start + width)
            start += width
        self.width = start
        draws = sum(s.stop - s.start for n, s in self.slices.items() if n.startswith("w"))
        self.noise = slice(0, 2 * draws)
        self.state = slice(self.slices["x"].start, start)
        self.plant = slice(draws, self.slices["y"].start)

    def has(self, name: str) -> bool:
        return name in self.slices

    def select(self, name: str) -> np.ndarray:
        """The (R, width) matrix picking block ``name`` out of a row."""
        s = self.slices[name]
        out = np.zeros((self.width, s.stop - s.start))
        out[s, :] = np.eye(s.stop - s.start)
        return out

    def zeros(self, width: int = 1) -> np.ndarray:
        return np.zeros((self.width, width))


class BatchFlight:
    """The batched loop of one ``BatchCase`` (see the module doc); ``fly(seeds)`` flies it."""

    def __init__(self, case: BatchCase, *, chunk: int | None = None) -> None:
        if case.n_steps < 1 or (chunk is not None and chunk < 1):
            raise ValueError(f"n_steps and chunk must be >= 1, got {case.n_steps}, {chunk}")
        self.case, self.chunk = case, chunk
        velocity = case.velocity_ft_s if case.profile is None else case.profile.velocity(0.0)
        plant = SampledPlant(velocity, case.dt, flexible=case.flexible, x0=case.x0)
        self.states, self.outputs = plant.states, plant.outputs
        self.x0 = plant.x.copy()
        law = case.law
        self.rows = indices(plant.outputs, law.measurements, "output")
        self.columns = indices(SURFACES, law.surfaces, "surface")
        if self.columns != sorted(self.columns):
            raise ValueError("the batch flies laws whose surfaces are in SURFACES order")
        self._grid = None if case.profile is None else model_grid(
            *case.profile.bounds, case.dt, flexible=case.flexible)
        self._plant_matrices = (plant.Ad, plant.Bd, plant.C, plant.D)
        self._check_faults()
        #: The surfaces that move (the law's and the faulted ones; the others hold their
        #: zero) and the held inputs the buffer carries: the gust, then those surfaces
        #: (``INPUTS`` indices).
        self.moving = sorted(set(self.columns) | {SURFACES.index(f.name) for f in case.faults
                                                  if f.kind != "bias"})
        self.held = (_GUST, *(_SURFACE_COLUMNS[j] for j in self.moving))
        self.signals = tuple(s for s in STATISTIC_SIGNALS if s in SURFACES or
                             s.endswith("_rate") or s in plant.outputs)
        #: The measured statistics signals (the ``y`` rows).
        self.measured = tuple(s for s in self.signals if s in plant.outputs)
        self.layout = self._layout()
        self._cache: dict[tuple, tuple[np.ndarray, ...]] = {}
        #: The steps where a step's matrices may change (None: every step, a profile).
        self.changes = None if case.profile is not None else frozenset(
            [n.start_step for n in case.noise] + [f.step for f in case.faults])
        self._departure_columns = [self.states.index(n) for n in ("alpha", "q", "Z_T")
                                   if n in self.states]
        self._departure_limits = np.array([
            {"alpha": case.bounds.alpha, "q": case.bounds.q, "Z_T": case.bounds.z_t}[n]
            for n in ("alpha", "q", "Z_T") if n in self.states])

    def row_of(self, held_input: int) -> int:
        """The buffer row holding the held input ``held_input`` (an ``INPUTS`` index)."""
        return self.layout.slices["vh"].start + self.held.index(held_input)

    def _check_faults(self) -> None:
        for fault in self.case.faults:
            if fault.kind == "bias" and fault.name not in self.case.law.measurements:
                raise ValueError(f"bias fault on {fault.name!r}: the law measures "
                                 f"{', '.join(self.case.law.measurements)}")

    def _layout(self) -> _Layout:
        case, m = self.case, len(self.columns)
        blocks = [(f"w{i}", noise.order) for i, noise in enumerate(case.noise)]
        blocks += [(f"n{i}", noise.order) for i, noise in enumerate(case.noise)]
        if case.theta_c is not None:
            blocks.append(("dc", 1))
        if case.gust_ft_s is not None:
            blocks.append(("dg", 1))
        if any(f.kind != "stuck" for f in case.faults):
            blocks.append(("one", 1))
        if case.limits is not None:
            blocks.append(("a", m))
            failed = [f for f in case.faults if f.kind == "failed"]
            if failed:
                blocks.append(("p", len(failed)))
        blocks += [("x", len(self.states)), ("vh", len(self.held))]
        if case.faults:
            blocks.append(("us", m))
        blocks.append(("y", len(self.measured)))
        return _Layout(blocks)

    def _matrices_at(self, k: int) -> tuple[float, tuple[np.ndarray, ...]]:
        """The airspeed (ft/s) and the plant's (Ad, Bd, C, D) flown at step k."""
        if self._grid is None:
            return self.case.velocity_ft_s, self._plant_matrices
        velocity = self.case.profile.velocity(k * self.case.dt)
        return velocity, self._grid.at(velocity)

    def _key(self, k: int, velocity: float) -> tuple:
        return (velocity, tuple(k >= n.start_step for n in self.case.noise),
                tuple(k >= f.step for f in self.case.faults))

    def _compose(self, key: tuple, matrices: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
        """(N, M, U, Y, I) of a step (see the module doc): the next noise states (on the
        layout's ``noise`` rows), the next loop state with the step's measured statistics
        signals, the law's commands, every measurement and the inputs (gust ft/s, theta_c
        rad/s; on its ``plant`` rows), each as the matrix that multiplies a realization's
        column from the left."""
        _, noise_on, faults_on = key
        L, case, law = self.layout, self.case, self.case.law
        Ad, Bd, C, D = matrices
        X, VH = L.select("x"), np.zeros((L.width, len(INPUTS)))
        VH[:, self.held] = L.select("vh")
        theta, gust = L.zeros(), L.zeros()
        for i, (noise, on) in enumerate(zip(case.noise, noise_on, strict=True)):
            if on:
                term = L.select(f"n{i}") @ (noise.scale * noise.c)[:, None]
                if noise.input == "gust":
                    gust = gust + term
                else:
                    theta = theta + term
        if L.has("dc"):
            theta = theta + L.select("dc")
        if L.has("dg"):
            gust = gust + L.select("dg")
        y = X @ C.T + VH @ D.T
        y_law = y[:, self.rows]
        active = [f for f, on in zip(case.faults, faults_on, strict=True) if on]
        for fault in active:
            if fault.kind == "bias":
                y_law[:, law.measurements.index(fault.name)] += (
                    fault.value * L.select("one")[:, 0])
        u_prev = L.select("us") if L.has("us") else VH[:, self.columns]
        U = y_law @ law.K_y.T + u_prev @ law.K_u.T + theta @ law.K_c[None, :]
        applied = L.select("a") if L.has("a") else U
        surfaces = VH[:, _SURFACE_COLUMNS].copy()
        surfaces[:, self.columns] = applied
        failed = [f for f in case.faults if f.kind == "failed"]
        for fault in active:
            j = SURFACES.index(fault.name) if fault.kind != "bias" else -1
            if fault.kind == "stuck":
                surfaces[:, j] = VH[:, _SURFACE_COLUMNS[j]]
            elif fault.kind == "failed":
                surfaces[:, j] = (L.select("p")[:, failed.index(fault)] if L.has("p")
                                  else fault.value * L.select("one")[:, 0])
        v = np.zeros((L.width, len(INPUTS)))
        v[:, _SURFACE_COLUMNS] = surfaces
        v[:, _GUST] = gust[:, 0]
        measured = y[:, [self.outputs.index(name) for name in self.measured]]
        parts = [X @ Ad.T + v @ Bd.T, v[:, self.held]]
        if L.has("us"):
            parts.append(applied)
        M = np.concatenate([*parts, measured], axis=1)
        noise_parts = []
        for i, (noise, on) in enumerate(zip(case.noise, noise_on, strict=True)):
            n_i = L.select(f"n{i}")
            noise_parts.append(n_i @ noise.phi.T + L.select(f"w{i}") @ noise.noise_factor.T
                               if on else n_i)
        N = np.concatenate(noise_parts, axis=1) if noise_parts else L.zeros(0)
        plant, noise = L.plant, L.noise
        inputs = np.column_stack([gust, theta])
        return (np.ascontiguousarray(N[noise].T),
                *(np.ascontiguousarray(a[plant].T) for a in (M, U, y, inputs)))

    def _step_matrices(self, k: int) -> tuple[np.ndarray, ...]:
        velocity, matrices = self._matrices_at(k)
        key = self._key(k, velocity)
        found = self._cache.get(key)
        if found is None:
            if len(self._cache) > 4:
                self._cache.clear()
            found = self._cache[key] = self._compose(key, matrices)
        return found

    # -- flying -------------------------------------------------------------------------

    def chunk_for(self, batch: int) -> int:
        """Steps per chunk for ``batch`` realizations: the given chunk, or as many as fit
        ``CHUNK_BYTES`` (8 to 256)."""
        if self.chunk is not None:
            return self.chunk
        return int(np.clip(CHUNK_BYTES // (8 * batch * self.layout.width), 8, 256))

    def fly(self, seeds: Sequence[int], *, levels: Sequence[tuple[str, float]] = (),
            record: bool = False) -> BatchResult:
        """Fly one realization per seed (see the module doc); ``levels``: (signal, level)
        pairs whose exceedance steps are counted; ``record``: also return every
        realization's histories as a ``SampledResponse`` and its inputs (gust ft/s,
        theta_c rad/s per step: ``BatchResult.inputs``; small batches)."""
        seeds = np.asarray(seeds, dtype=np.int64)
        level_index = [(self.signals.index(name), float(value)) for name, value in levels]
        run = _Run(self, seeds, level_index, record)
        n_steps = self.case.n_steps
        for start in range(0, n_steps, run.T):
            run.chunk(start, min(run.T, n_steps - start))
            if not run.active.any():
                break
        result = BatchResult(seeds, self.signals, run.sumsq.T.copy(), run.peak.T.copy(),
                             run.samples, tuple((n, float(v)) for n, v in levels),
                             run.above.T.copy(), run.limited, run.steps, run.reasons)
        if record:
            result.record = run.responses()
            result.inputs = run.inputs
        return result


class _Run:
    """The buffers and accumulators of one ``BatchFlight.fly``. The buffer is time-major and
    holds each step's rows as columns, (T + 1, width, B): every operation of a step, the
    product and the clipping alike, runs along contiguous realizations."""

    def __init__(self, flight: BatchFlight, seeds: np.ndarray, levels: list[tuple[int, float]],
                 record: bool) -> None:
        self.flight, self.levels, self.record = flight, levels, record
        case, L = flight.case, flight.layout
        B, T = len(seeds), flight.chunk_for(len(seeds))
        self.T = T
        self.buf = np.zeros((T + 1, L.width, B))
        self.buf[0, L.slices["x"]] = flight.x0[:, None]
        self.raw = np.empty((T, len(flight.columns), B)) if L.has("a") else None
        self.generators = [[np.random.default_rng(int(s) + n.seed_offset) for s in seeds]
                           for n in case.noise]
        for i, (noise, gens) in enumerate(zip(case.noise, self.generators, strict=True)):
            init = np.stack([g.standard_normal(noise.order) for g in gens])
            self.buf[0, L.slices[f"n{i}"]] = noise.initial_factor @ init.T
        if L.has("one"):
            self.buf[:, L.slices["one"]] = 1.0
        self._draws = [np.empty((B, DRAW_STEPS * n.order + DRAW_PAD)) for n in case.noise]
        self._next = [DRAW_STEPS] * len(case.noise)
        S = len(flight.signals)
        self.sumsq, self.peak = np.zeros((S, B)), np.zeros((S, B))
        self.samples = np.zeros(B, dtype=np.int64)
        self.above = np.zeros((len(levels), B), dtype=np.int64)
        self.limited = np.zeros(B, dtype=np.int64)
        self.steps = np.zeros(B, dtype=np.int64)
        self.active = np.ones(B, dtype=bool)
        self.reasons = [""] * B
        y, moving = L.slices["y"], flight.moving
        first = flight.row_of(_SURFACE_COLUMNS[moving[0]])
        #: Rows of the buffer holding the moving surfaces, whose rates are computed; and the
        #: block of rows from them to ``y``.
        self._rate_rows = slice(first, first + len(moving))
        self._block_rows = slice(first, y.stop)
        self._rates = np.empty((self.T, len(moving), B))
        #: Each statistics signal's source: (signal index, 0 the block or 1 the rates, row).
        sources = []
        for i, name in enumerate(flight.signals):
            surface = name[:-len("_rate")] if name.endswith("_rate") else name
            if surface in SURFACES:
                j = SURFACES.index(surface)
                if j in moving:
                    sources.append((i, int(name != surface), moving.index(j)))
            else:
                sources.append((i, 0, y.start - first + flight.measured.index(name)))
        self._sources = [np.array([(i, r) for i, src, r in sources if src == which],
                                  dtype=int).reshape(-1, 2) for which in (0, 1)]
        where = {i: (src, r) for i, src, r in sources}
        self._level_sources = [(*where[s], level) if s in where else None
                               for s, level in levels]
        if case.limits is not None:
            cols = flight.columns
            self.rate_step = (case.limits.rate[cols] * case.dt)[:, None]
            self.position = case.limits.position[cols][:, None]
            self.low = -self.position
            self.lo = np.empty((len(cols), B))
            self.hi = np.empty((len(cols), B))
            self._failed = [(f, SURFACES.index(f.name)) for f in case.faults
                            if f.kind == "failed"]
        self.history: list[tuple[np.ndarray, ...]] = []

    def _fill_draws(self, i: int, first: int, count: int) -> None:
        """Noise i's draws into rows first .. count - 1 of the chunk. Each realization's
        generator draws ``DRAW_STEPS`` steps in one call; they are turned step-major into the
        rows in blocks of ``TRANSPOSE_BLOCK`` realizations (a transpose that stays in
        cache)."""
        q = self.flight.case.noise[i].order
        raw = self._draws[i][:, :DRAW_STEPS * q]
        draws = raw.reshape(len(raw), DRAW_STEPS, q)
        cols, row = self.flight.layout.slices[f"w{i}"], first
        while row < count:
            if self._next[i] == DRAW_STEPS:
                for b, g in enumerate(self.generators[i]):
                    g.standard_normal(out=raw[b])
                self._next[i] = 0
            n, j = min(count - row, DRAW_STEPS - self._next[i]), self._next[i]
            target = self.buf[row:row + n, cols]
            for b in range(0, draws.shape[0], TRANSPOSE_BLOCK):
                target[:, :, b:b + TRANSPOSE_BLOCK] = (
                    draws[b:b + TRANSPOSE_BLOCK, j:j + n].transpose(1, 2, 0))
            self._next[i] += n
            row += n

    def chunk(self, start: int, count: int) -> None:
        """Fly steps start .. start + count - 1 and fold them into the statistics."""
        flight, buf, L = self.flight, self.buf, self.flight.layout
        case = flight.case
        for i, noise in enumerate(case.noise):
            self._fill_draws(i, max(noise.start_step - start, 0), count)
        if L.has("dc"):
            buf[:count, L.slices["dc"]] = case.theta_c[start:start + count, None, None]
        if L.has("dg"):
            buf[:count, L.slices["dg"]] = case.gust_ft_s[start:start + count, None, None]
        Ys, Us = [], []
        with np.errstate(over="ignore", invalid="ignore"):
            self._steps(start, count, Ys, Us)
            self._statistics(start, count)
        if self.record:
            self._keep(count, Ys, Us)
        buf[0] = buf[count]

    def _steps(self, start: int, count: int, Ys: list, Us: list) -> None:
        flight, buf, L = self.flight, self.buf, self.flight.layout
        state = L.state
        a_cols = L.slices.get("a")
        prev = L.slices["us"] if L.has("us") else slice(
            flight.row_of(_SURFACE_COLUMNS[flight.columns[0]]),
            flight.row_of(_SURFACE_COLUMNS[flight.columns[-1]]) + 1)
        plant, noise = L.plant, L.noise
        noise_states = slice(noise.stop // 2, noise.stop)
        changes = flight.changes
        for t in range(count):
            k = start + t
            if changes is None or k in changes or t == 0:
                N, M, U, Y, V = flight._step_matrices(k)
            row = buf[t]
            if a_cols is not None:
                raw = self.raw[t]
                np.matmul(U, row[plant], out=raw)
                previous = row[prev]
                np.subtract(previous, self.rate_step, out=self.lo)
                np.add(previous, self.rate_step, out=self.hi)
                applied = row[a_cols]
                np.maximum(raw, self.lo, out=applied)
                np.minimum(applied, self.hi, out=applied)
                np.maximum(applied, self.low, out=applied)
                np.minimum(applied, self.position, out=applied)
                if self._failed:
                    self._failed_surfaces(row, k)
            np.matmul(M, row[plant], out=buf[t + 1, state])
            if noise.stop:
                np.matmul(N, row[noise], out=buf[t + 1, noise_states])
            if self.record:
                Ys.append((Y, V))
                Us.append(U)

    def _failed_surfaces(self, row: np.ndarray, k: int) -> None:
        """The plant's limits on the value a failed surface is driven to (limits on)."""
        flight, L = self.flight, self.flight.layout
        limits, dt = flight.case.limits, flight.case.dt
        for i, (fault, j) in enumerate(self._failed):
            if k < fault.step:
                continue
            held = row[flight.row_of(_SURFACE_COLUMNS[j])]
            step = limits.rate[j] * dt
            value = np.clip(fault.value, held - step, held + step)
            row[L.slices["p"].start + i] = np.clip(value, -limits.position[j],
                                                   limits.position[j])

    def _statistics(self, start: int, count: int) -> None:
        """Fold the chunk into the accumulators. A realization whose next states in the
        chunk pass a departure bound or are not finite is checked step by step with
        ``departure``: its statistics end at the departing step."""
        flight, L = self.flight, self.flight.layout
        x = self.buf[1:count + 1, L.slices["x"]]
        high, low = np.maximum.reduce(x, axis=0), np.minimum.reduce(x, axis=0)
        suspect = ~(np.isfinite(high).all(axis=0) & np.isfinite(low).all(axis=0))
        if flight._departure_columns:
            cols = flight._departure_columns
            reach = np.maximum(high[cols], -low[cols])
            suspect |= (reach > flight._departure_limits[:, None]).any(axis=0)
        suspect &= self.active
        steps = np.where(self.active, count, 0)
        done = np.zeros(len(self.active), dtype=bool)
        for b in np.flatnonzero(suspect):
            t = self._departure_step(b, count)
            if t is not None:
                steps[b], done[b] = t + 1, True
        self.steps += steps
        if L.has("a"):
            valid = np.arange(count)[:, None] < steps
            self.limited += (self._limited(start, count) & valid).sum(axis=0)
        first = max(flight.case.statistics_start - start, 0)
        if first < count:
            self._accumulate(first, count, steps - first, done)
        if done.any():
            self.active[done] = False
            self.buf[count, :, done] = 0.0
            if L.has("one"):
                self.buf[count, L.slices["one"].start, done] = 1.0

    def _accumulate(self, first: int, count: int, flown: np.ndarray, cut: np.ndarray) -> None:
        """Add steps first .. count - 1 to the sums, peaks and level counts; realization b
        contributes its first ``flown[b]`` of them (all unless ``cut[b]``). The signals are
        the rows of the buffer (the held surfaces and ``y`` of the next rows) and the
        moving surfaces' rates (the change of their rows over a step / dt)."""
        buf, B = self.buf, self.buf.shape[2]
        rates = self._rates[:count - first]
        rows = self._rate_rows
        np.subtract(buf[first + 1:count + 1, rows], buf[first:count, rows], out=rates)
        rates *= 1.0 / self.flight.case.dt
        arrays = (buf[first + 1:count + 1, self._block_rows], rates)
        S = len(self.flight.signals)
        sumsq, peak = np.zeros((S, B)), np.zeros((S, B))
        for values, source in zip(arrays, self._sources, strict=True):
            if len(source):
                signal, row = source[:, 0], source[:, 1]
                sumsq[signal] = np.einsum("tsb,tsb->sb", values, values)[row]
                peak[signal] = np.maximum(np.maximum.reduce(values, axis=0),
                                          -np.minimum.reduce(values, axis=0))[row]
        above = np.zeros((len(self.levels), B), dtype=np.int64)
        for j, source in enumerate(self._level_sources):
            if source is not None:
                which, row, level = source
                above[j] = np.count_nonzero(np.abs(arrays[which][:, row]) > level, axis=0)
        for b in np.flatnonzero(cut & (flown > 0)):
            parts = [values[:flown[b], :, b] for values in arrays]
            for part, source in zip(parts, self._sources, strict=True):
                if len(source):
                    signal, row = source[:, 0], source[:, 1]
                    sumsq[signal, b] = np.einsum("ts,ts->s", part, part)[row]
                    peak[signal, b] = np.abs(part).max(axis=0)[row]
            above[:, b] = [0 if src is None else np.count_nonzero(
                np.abs(parts[src[0]][:, src[1]]) > src[2]) for src in self._level_sources]
        flown = np.clip(flown, 0, None)
        keep = flown > 0
        self.sumsq += np.where(keep, sumsq, 0.0)
        np.maximum(self.peak, np.where(keep, peak, 0.0), out=self.peak)
        self.above += np.where(keep, above, 0)
        self.samples += flown

    def _departure_step(self, b: int, count: int) -> int | None:
        """The step of the chunk whose next state departs for realization b, if any (its
        reason kept), by ``fsw_plant.envelope.departure`` on each next state."""
        flight, x = self.flight, self.buf[1:count + 1, self.flight.layout.slices["x"], b]
        for t in range(count):
            reason = departure(flight.states, x[t], flight.case.bounds)
            if reason is not None:
                self.reasons[b] = reason
                return t
        return None

    def _limited(self, start: int, count: int) -> np.ndarray:
        """(count, B): whether the plant's limits were active on a step (as ``fly`` counts)."""
        flight, L = self.flight, self.flight.layout
        differs = self.raw[:count] != self.buf[:count, L.slices["a"]]
        k = start + np.arange(count)
        for fault in flight.case.faults:
            if fault.kind != "bias" and SURFACES.index(fault.name) in flight.columns:
                column = flight.columns.index(SURFACES.index(fault.name))
                differs[k >= fault.step, column] = False
        limited = differs.any(axis=1)
        if L.has("p"):
            for i, (fault, _) in enumerate(self._failed):
                value = self.buf[:count, L.slices["p"].start + i]
                limited |= (value != fault.value) & (k >= fault.step)[:, None]
        return limited

    def _keep(self, count: int, Ys: list[np.ndarray], Us: list[np.ndarray]) -> None:
        L = self.flight.layout
        rows = self.buf[:count, L.plant]
        y = np.matmul(np.stack([Y for Y, _ in Ys]), rows)
        inputs = np.matmul(np.stack([V for _, V in Ys]), rows)
        u = self.raw[:count].copy() if self.raw is not None else np.matmul(np.stack(Us), rows)
        x = self.buf[1:count + 1, L.slices["x"]].copy()
        self.history.append((x, y, u, inputs))

    def responses(self) -> list[SampledResponse]:
        """Each realization's histories, cut where ``fly`` stops."""
        from fsw_sas.offline import SampledResponse

        flight, dt = self.flight, self.flight.case.dt
        x, y, u = (np.concatenate([h[i] for h in self.history]) for i in range(3))
        inputs = np.concatenate([h[3] for h in self.history])
        self.inputs = [(inputs[:, 0, b], inputs[:, 1, b]) for b in range(x.shape[2])]
        out = []
        for b in range(x.shape[2]):
            n = int(self.steps[b])
            departed = self.reasons[b]
            states = np.vstack([flight.x0, x[:n - 1 if departed else n, :, b]])
            out.append(SampledResponse(t=dt * np.arange(len(states)), x=states,
                                       y=y[:n, :, b], u=u[:n, :, b], departed=departed,
                                       limited_steps=int(self.limited[b])))
        return out
