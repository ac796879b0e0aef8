"""The paper's designs on hardware, and designs made on the hardware: figures and the choice.

Every figure is taken in the loop that flies on a profile (fsw_sas.hardware_margins): the
frame loop of the computer's law, gains fixed at the design velocity unless said.

- ``figures``: one law on one profile: the margins at the design velocity (loop at a time
  and multiloop, fsw_sas.margins.Margins), the first instabilities above and below it with
  the gains fixed (fsw_sas.flutter, named by eigenvector), the bending root's damping in the
  frame loop, the peak of |q| over 3 s after the paper's sharp gust (8.73 ft/s at t = 0, as
  alpha(0) = gust / V, flown offline by fsw_sas.hardware_offline without noise), and the
  surface activity under the paper's stick noise (fsw_sas.hardware_rms; Table 6's setting).
  ``ideal_figures`` gives the same for a ControlLaw on the paper's model at the graph's dt.
- ``buildup``: a paper design's margins as the hardware is added piece by piece (servos at
  the plant's step, the 40 Hz frame, the delay, the filters): which part of the sampled
  margin collapse was the one-sample algebraic loop through D and which is physical.
- ``search`` / ``recommend``: designs on the hardware (fsw_sas.hardware_design) on a grid of
  weights, and the one chosen: among those meeting every one of ``CRITERIA`` (below), the
  largest multiloop disk margin.

- ``delay_bound``: what the airframe's unstable real root p and the loop's total delay tau
  allow any law: the complementary sensitivity T = I - S at the servo inputs must be 1 at p
  (in the root's direction), and a delay tau makes it T = e^(-s tau) T0 with T0 stable, so
  its peak is at least e^(p tau) (the maximum modulus principle, [SP-2005] in
  docs/hardware.md); the balanced disk margin 1 / ||S - I/2|| = 1 / ||I/2 - T|| is then at
  most 1 / (e^(p tau) - 1/2). tau sums the servo's low-frequency lag, half the frame (the
  hold), the computation delay and the sensor filter's group delay; only the hold and the
  delay are true delays (the lags are minimum phase: a law could lead them back, paying
  with gain where the bending mode and the frame's Nyquist frequency are), so the bound
  counted with all of tau is the physics' estimate, with the true delays alone its floor.

Criteria of a design on hardware, at the design velocity:

- ``6 dB / 45 deg``: MIL-F-9490D's margins, every loop broken at a time, in the frame loop;
- ``flutter margin``: its first aircraft-mode instability above the design velocity at least
  fsw_sas.structural.FLUTTER_MARGIN (15 %) above it;
- ``rate limits``: under RATE_LIMITED_SHARE of the plant steps beyond a servo's rate limit
  under the stick noise (the issue's 1 %);
- ``gust q peak``: at most fsw_sas.structural.PITCH_GUST_RATIO times the paper's design of
  the same surfaces flown on the same hardware with the servo-model compensation (the
  attitude SAS keeps its job; on the paper's model, whose surfaces move at once, every
  hardware loop's peak is 3 to 6 times larger: the unstable airframe diverges while the
  servos and the frame catch up).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.hardware.computer import FlightComputer
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import HardwareProfile
from fsw_plant.model import SURFACES, linearize
from fsw_plant.names import indices
from fsw_plant.paper import DESIGN_VELOCITY, SHARP_GUST_FT_S
from fsw_sas.cases import CASES, DesignCase, case_margins
from fsw_sas.control_law import ControlLaw
from fsw_sas.eigen import group_shares
from fsw_sas.flutter import Boundary, aircraft_roots, case_roots, first_instability
from fsw_sas.frame_law import FrameLaw
from fsw_sas.hardware_design import design_on_hardware
from fsw_sas.hardware_margins import (
    frame_closed_loop,
    frame_loop_arrays,
    frame_margins,
    frame_roots,
)
from fsw_sas.hardware_offline import fly_hardware
from fsw_sas.hardware_rms import StickActivity, ideal_stick_activity, stick_activity
from fsw_sas.margins import Margins
from fsw_sas.offline import sampled_loop
from fsw_sas.saturated import fixed_law
from fsw_sas.structural import FLUTTER_MARGIN, PITCH_GUST_RATIO
from fsw_sas.synthesis import SynthesisError

#: The issue's target: at most 1 % of commands (here plant steps) at a rate limit.
RATE_LIMITED_SHARE = 0.01
CRITERIA = ("6 dB / 45 deg", "flutter margin", "rate limits", "gust q peak")
#: How much faster than the profile's the build-up's first servos are: a time constant of
#: a few plant steps (x29: 200 rad/s, 5 ms), slow enough that the surface does not reach its
#: command within one step (the one-sample loop through D) and fast enough to cost little
#: phase.
FAST_SERVO = 10.0
#: The plant step of every hardware figure, s (the graph's default).
DT = 1e-3
#: Sharp-gust response horizon, s.
GUST_HORIZON_S = 3.0
#: The weight grid of ``search``: rho, Z_T_dot weight, servo-rate weight.
RHOS = (10.0, 25.0, 100.0, 250.0)
Z_T_DOT_WEIGHTS = (0.0, 1.0, 3.0, 10.0, 30.0, 100.0)
RATE_WEIGHTS = (0.0, 0.1)
#: What ``recommend`` picks on x29 at the design velocity over the grid (surfaces, rho,
#: Z_T_dot weight, rate weight; tests/test_hardware_study.py checks it).
RECOMMENDED_X29 = ("both", 100.0, 10.0, 0.1)


def recommended_weights(recommended: tuple[str, float, float, float] = RECOMMENDED_X29
                        ) -> dict[str, float]:
    """The keywords of fsw_sas.hardware_design.design_on_hardware for a recommendation."""
    surfaces, rho, z_t_dot_weight, rate_weight = recommended
    return {"rho": rho, "gamma": CASES[surfaces].gamma, "beta": CASES[surfaces].beta,
            "z_t_dot_weight": z_t_dot_weight, "rate_weight": rate_weight}


@dataclass(frozen=True)
class DelayBound:
    """The margin the unstable airframe root allows behind the loop's delay (module doc):
    ``unstable_root`` p (1/s) at ``velocity`` ft/s, ``lags`` (s) by part: ``servo`` (the
    slowest surface's low-frequency lag, 1/w or 2 zeta/w), ``hold`` (half the frame),
    ``delay`` (the computation delay), ``filter`` (the slowest sensor filter's group delay at
    low frequency, 1/w or 2 zeta/w)."""

    velocity: float
    unstable_root: float
    lags: dict[str, float]

    @property
    def tau(self) -> float:
        """The loop's total delay, s."""
        return sum(self.lags.values())

    @property
    def pure_delay(self) -> float:
        """Its true delays (the hold and the computation delay), s."""
        return self.lags["hold"] + self.lags["delay"]

    def peak_t(self, tau: float | None = None) -> float:
        """The least peak of |T| any stabilizing law can have, e^(p tau) (default: ``tau``)."""
        return math.exp(self.unstable_root * (self.tau if tau is None else tau))

    def disk_margin(self, tau: float | None = None) -> float:
        """The largest balanced disk margin any law can have, 1 / (e^(p tau) - 1/2)."""
        return 1.0 / (self.peak_t(tau) - 0.5)


def _lag(bandwidth: float | None, damping: float | None) -> float:
    """Low-frequency group delay (s) of a first-order lag (damping None) or a second-order
    one; 0 for none."""
    if bandwidth is None:
        return 0.0
    return (1.0 if damping is None else 2.0 * damping) / bandwidth


def delay_bound(hardware: HardwareProfile, velocity: float = DESIGN_VELOCITY,
                measurements: tuple[str, ...] = ()) -> DelayBound:
    """``DelayBound`` of ``hardware`` at ``velocity`` ft/s (flexible airframe), the filter lag
    the slowest among ``measurements`` (default: every measurement of the profile)."""
    lam = np.linalg.eigvals(linearize(velocity).A)
    p = float(np.max(lam.real[np.abs(lam.imag) < 1e-9 * np.abs(lam).max()]))
    names = measurements or tuple(hardware.sensors)
    servos = hardware.servos.values() if hardware.servos is not None else ()
    computer = hardware.computer
    lags = {"servo": max((_lag(v.bandwidth_rad_s, v.damping) for v in servos), default=0.0),
            "hold": 0.5 * (computer.frame_s or 0.0), "delay": computer.delay_s,
            "filter": max((_lag(hardware.sensor(y).bandwidth_rad_s, hardware.sensor(y).damping)
                           for y in names), default=0.0)}
    return DelayBound(velocity, p, lags)


@dataclass(frozen=True)
class Figures:
    """One law on one profile (module doc): ``margins`` (one loop), the first instabilities
    ``upper`` / ``lower`` (fixed gains), the bending root's damping ratio and frequency
    (rad/s), the sharp gust's |q| peak (rad/s), ``activity`` under the stick noise."""

    label: str
    profile: str
    margins: Margins
    upper: Boundary
    lower: Boundary
    bending_damping: float
    bending_frequency: float
    gust_q_peak: float
    activity: StickActivity | None

    def as_dict(self) -> dict:
        return {"label": self.label, "profile": self.profile, "margins": self.margins.row(0),
                "upper_boundary": self.upper.as_dict(), "lower_boundary": self.lower.as_dict(),
                "bending_damping": self.bending_damping,
                "bending_frequency_rad_s": self.bending_frequency,
                "gust_q_peak_rad_s": self.gust_q_peak,
                "stick": None if self.activity is None else self.activity.as_dict()}


def _bending_root(lam: np.ndarray, vectors: np.ndarray, states: tuple[str, ...],
                  dt: float | None) -> tuple[float, float]:
    """(damping, frequency) of the oscillatory root whose eigenvector (aircraft rows, the
    first ``len(states)``) is the most bending; roots z of a sampled loop (``dt`` s; s =
    ln z / dt, so the damping is -Re(ln z) / |ln z|) or s of a continuous one."""
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.log(lam.astype(complex)) / dt if dt is not None else lam.astype(complex)
        shares = np.nan_to_num(group_shares(vectors[:len(states)], states)["bending"])
    oscillatory = np.isfinite(s) & (np.abs(s.imag) > 1.0)
    i = int(np.argmax(np.where(oscillatory, shares, -1.0)))
    return float(-s[i].real / abs(s[i])), float(abs(s[i].imag))


def airframe_bending(velocity: float = DESIGN_VELOCITY) -> tuple[float, float]:
    """(damping, frequency rad/s) of the flexible airframe's own bending root at ``velocity``
    ft/s, no control: what a law that leaves the bending alone keeps."""
    model = linearize(velocity)
    lam, vectors = np.linalg.eig(model.A)
    return _bending_root(lam, vectors, tuple(model.state_labels), None)


def _gust_peak(hardware: HardwareProfile, law: FrameLaw, velocity: float) -> float:
    quiet = hardware.with_("quiet", sensors={k: v.__class__(v.bandwidth_rad_s, v.damping)
                                             for k, v in hardware.sensors.items()})
    x0 = np.zeros(len(linearize(velocity).state_labels))
    x0[1] = SHARP_GUST_FT_S / velocity
    plant = HardwarePlant(velocity, DT, quiet, x0=x0)
    steps = round(GUST_HORIZON_S / DT)
    run = fly_hardware(plant, law, np.zeros(steps), np.zeros(steps))
    return float(np.max(np.abs(run.z[:, run.states.index("q")])))


def figures(label: str, hardware: HardwareProfile, law: FrameLaw,
            velocity: float = DESIGN_VELOCITY, *, activity: bool = True,
            boundaries: bool = True) -> Figures:
    """The figures of ``law`` (gains fixed) on ``hardware`` at ``velocity`` ft/s (without
    ``boundaries``: no search for the first instabilities, ``velocity`` None)."""
    arrays = frame_loop_arrays(hardware, [velocity], law, DT)
    margins = frame_margins(arrays)
    frame = arrays.frame
    if boundaries:
        roots = frame_roots(hardware, law, DT)
        upper, lower = (first_instability(roots, arrays.aircraft_states, velocity, d,
                                          dt=frame) for d in ("up", "down"))
    else:
        upper, lower = (Boundary(velocity, d, None) for d in ("up", "down"))
    lam, vec = np.linalg.eig(frame_closed_loop(arrays)[0])
    damping, frequency = _bending_root(lam, vec, arrays.aircraft_states, frame)
    stick = None
    if activity and margins.stable[0]:
        stick = stick_activity(hardware, velocity, law, DT)
    peak = _gust_peak(hardware, law, velocity) if margins.stable[0] else float("inf")
    return Figures(label, hardware.name, margins, upper, lower, damping, frequency, peak, stick)


def ideal_figures(label: str, case: DesignCase, law: ControlLaw,
                  velocity: float = DESIGN_VELOCITY) -> Figures:
    """The same figures for ``law`` on the paper's model sampled at DT (the graph's loop;
    its boundaries are the sampled loop's aircraft modes, the feedthrough (Nyquist) roots
    left out, which the plant node's rate limit holds; fsw_sas.flutter)."""
    margins = case_margins(case, [velocity], velocity, dt=DT)
    roots = case_roots(case, velocity, DT)
    upper, lower = (first_instability(aircraft_roots(roots), case.plant_states, velocity, d,
                                      dt=DT) for d in ("up", "down"))
    lam, vec = roots(np.array([velocity]))
    damping, frequency = _bending_root(lam[0], vec[0], case.plant_states, DT)
    cols = indices(SURFACES, law.surfaces, "surface")
    stick = ideal_stick_activity(velocity, law, DT, DEFAULT_LIMITS.rate[cols],
                                 flexible=case.plant_flexible)
    x0 = np.zeros(len(case.plant_states))
    x0[1] = SHARP_GUST_FT_S / velocity
    run = sampled_loop(velocity, case.plant_flexible, law, DT, round(GUST_HORIZON_S / DT), x0)
    peak = float(np.max(np.abs(run.x[:, case.plant_states.index("q")])))
    return Figures(label, "ideal", margins, upper, lower, damping, frequency, peak, stick)


def buildup(case: DesignCase, hardware: HardwareProfile,
            velocity: float = DESIGN_VELOCITY) -> list[tuple[str, Margins]]:
    """``case``'s design (fixed at ``velocity``) as the hardware is added: the continuous
    loop and the graph's 1 ms loop on the paper's model, then, flown literally and with the
    servo-model compensation, servos FAST_SERVO times faster than the profile's at 1 ms (the
    algebraic loop gone, the servo lag still small), the profile's servos at 1 ms, at the
    frame, with the delay, with the filters (the profile itself)."""
    law = fixed_law(case, velocity)
    steps = [("paper's model, continuous", case_margins(case, [velocity], velocity)),
             ("paper's model, 1 ms (today's graph)",
              case_margins(case, [velocity], velocity, dt=DT))]
    computer = hardware.computer
    fast = {s: replace(sv, bandwidth_rad_s=FAST_SERVO * sv.bandwidth_rad_s)
            for s, sv in hardware.servos.items()}
    stages = [(f"servos {FAST_SERVO:g}x faster, 1 ms",
               hardware.with_("fast", servos=fast, sensors={}, computer=FlightComputer())),
              ("servos, 1 ms", hardware.with_("s", sensors={}, computer=FlightComputer())),
              ("+ frame", hardware.with_("f", sensors={}, computer=FlightComputer(
                  computer.frame_s))),
              ("+ delay", hardware.with_("d", sensors={})),
              ("+ filters", hardware)]
    for name, stage in stages:
        for kind, frame_law in (("as printed", FrameLaw.literal(law)),
                                ("compensated", FrameLaw.compensated(law, stage, DT))):
            margins = frame_margins(frame_loop_arrays(stage, [velocity], frame_law, DT))
            steps.append((f"{name}, {kind}", margins))
    return steps


@dataclass(frozen=True)
class Candidate:
    """A design on hardware: its weights, figures and which CRITERIA it meets."""

    surfaces: str
    rho: float
    z_t_dot_weight: float
    rate_weight: float
    law: FrameLaw
    figures: Figures
    met: dict[str, bool]

    @property
    def passes(self) -> bool:
        return all(self.met.values())


def criteria(fig: Figures, paper: Figures, velocity: float = DESIGN_VELOCITY
             ) -> dict[str, bool]:
    """Which CRITERIA ``fig`` meets against ``paper`` (the paper's design of the same surfaces
    on the same hardware, compensated)."""
    boundary = fig.upper.velocity
    share = -1.0 if fig.activity is None else float(np.max(fig.activity.rate_limited_share))
    return {"6 dB / 45 deg": bool(fig.margins.meets_classical[0]),
            "flutter margin": boundary is None or boundary >= FLUTTER_MARGIN * velocity,
            "rate limits": 0.0 <= share < RATE_LIMITED_SHARE,
            "gust q peak": fig.gust_q_peak <= PITCH_GUST_RATIO * paper.gust_q_peak}


def search(hardware: HardwareProfile, surfaces: str, paper: Figures,
           velocity: float = DESIGN_VELOCITY) -> list[Candidate]:
    """Designs of ``surfaces`` ('canard', 'flaperon', 'both') on ``hardware`` over the weight
    grid (RHOS x Z_T_DOT_WEIGHTS x RATE_WEIGHTS), judged against ``paper`` (``criteria``);
    the full figures only for the designs that keep 6 dB / 45 deg (the others' figures stop
    at their margins)."""
    gamma, beta = CASES[surfaces].gamma, CASES[surfaces].beta
    out = []
    for rho, w, rate in itertools.product(RHOS, Z_T_DOT_WEIGHTS, RATE_WEIGHTS):
        try:
            design = design_on_hardware(hardware, velocity, DT, rho=rho, gamma=gamma,
                                        beta=beta, z_t_dot_weight=w, rate_weight=rate)
        except SynthesisError:
            continue
        arrays = frame_loop_arrays(hardware, [velocity], design.law, DT)
        margins = frame_margins(arrays)
        label = f"{surfaces}, rho {rho:g}, Z_T_dot weight {w:g}, rate weight {rate:g}"
        if margins.meets_classical[0]:
            fig = figures(label, hardware, design.law, velocity)
            met = criteria(fig, paper, velocity)
        else:
            fig = Figures(label, hardware.name, margins, Boundary(velocity, "up", None),
                          Boundary(velocity, "down", None), float("nan"), float("nan"),
                          float("nan"), None)
            met = dict.fromkeys(CRITERIA, False)
        out.append(Candidate(surfaces, rho, w, rate, design.law, fig, met))
    return out


def recommend(candidates: list[Candidate]) -> Candidate | None:
    """The candidate of the largest multiloop disk margin among those meeting every
    criterion (the first on a tie); None if none does."""
    passing = [c for c in candidates if c.passes]
    if not passing:
        return None
    return max(passing, key=lambda c: float(c.figures.margins.multiloop_disk_margin[0]))
