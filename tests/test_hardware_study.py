"""The hardware study's claims (docs/hardware.md): what the sampled-margin collapse was, the
paper's designs on x29, the design made on x29 and the band, the fsw-envelope ramp."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from fsw_bringup_scripts.beyond_paper import ENVELOPE, envelope_disturbances
from fsw_bringup_scripts.hardware_report import FIGURE_HEAD, _figure_row
from fsw_bringup_scripts.hardware_section import designs, recommended_label
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import X29
from fsw_plant.model import linearize
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_sas.cases import CASES
from fsw_sas.frame_law import FrameLaw
from fsw_sas.frequency_response import frequency_grid
from fsw_sas.hardware_design import design_on_hardware, schedule_on_hardware
from fsw_sas.hardware_margins import (
    FrameLoop,
    frame_closed_loop,
    frame_loop_arrays,
    frame_margins,
    frame_spectral_radius,
)
from fsw_sas.hardware_offline import fly_hardware
from fsw_sas.hardware_study import (
    DT,
    FAST_SERVO,
    RATE_LIMITED_SHARE,
    RECOMMENDED_X29,
    airframe_bending,
    buildup,
    delay_bound,
    figures,
    recommend,
    recommended_weights,
    search,
)
from fsw_sas.margins import REQUIRED_DISK_MARGIN
from fsw_sas.saturated import fixed_law


@pytest.fixture(scope="module", autouse=True)
def one_blas_thread():
    """Small matrices: BLAS threads only cost here (as fsw-paper runs)."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield


@pytest.fixture(scope="module")
def steps():
    return {name: dict(buildup(CASES[name], X29)) for name in ("canard", "flaperon", "both")}


@pytest.mark.parametrize("name", ["canard", "both"])
def test_the_sampled_collapse_was_the_algebraic_loop(steps, name):
    """Today's 1 ms loop misses 6 dB; servos a few plant steps slow (the one-sample loop
    through D gone) and the compensation give back nearly the continuous margin."""
    s = steps[name]
    continuous = s["paper's model, continuous"].multiloop_disk_margin[0]
    today = s["paper's model, 1 ms (today's graph)"]
    fast = s[f"servos {FAST_SERVO:g}x faster, 1 ms, compensated"]
    assert not today.meets_classical[0]
    assert fast.multiloop_disk_margin[0] >= 0.9 * continuous
    assert fast.multiloop_disk_margin[0] > today.multiloop_disk_margin[0] + 0.2


@pytest.mark.parametrize("name", ["canard", "both"])
def test_as_printed_the_canard_designs_need_an_instantaneous_surface(steps, name):
    assert not any(m.stable[0] for label, m in steps[name].items() if "as printed" in label)


def test_no_paper_design_keeps_6_db_45_deg_on_x29(steps):
    for s in steps.values():
        assert not s["+ filters, compensated"].meets_classical[0]
        assert not s["+ filters, as printed"].meets_classical[0]


@pytest.fixture(scope="module")
def candidates():
    out = []
    for name in ("canard", "flaperon", "both"):
        paper = figures(name, X29, FrameLaw.compensated(fixed_law(CASES[name],
                                                                  DESIGN_VELOCITY), X29, DT))
        out += search(X29, name, paper)
    return out


def test_the_recommendation_on_x29(candidates):
    chosen = recommend(candidates)
    assert (chosen.surfaces, chosen.rho, chosen.z_t_dot_weight, chosen.rate_weight) == \
        RECOMMENDED_X29
    fig = chosen.figures
    assert fig.margins.meets_classical[0]
    assert fig.margins.multiloop_disk_margin[0] < REQUIRED_DISK_MARGIN   # the physics' limit
    assert np.all(fig.activity.rate_limited_share < RATE_LIMITED_SHARE)
    # and it is far better than the paper's designs on the same hardware
    paper = [c for c in candidates if c.surfaces == "both"]
    assert all(c.figures.margins.multiloop_disk_margin[0] <= fig.margins.multiloop_disk_margin[0]
               for c in paper)


def test_the_multiloop_target_is_met_at_low_speed():
    design = design_on_hardware(X29, 400.0, DT, rho=10.0, gamma=0.0, beta=1.0,
                                z_t_dot_weight=100.0, rate_weight=0.1)
    margins = frame_margins(frame_loop_arrays(X29, [400.0], design.law, DT))
    assert margins.meets_disk[0] and margins.meets_classical[0]


def test_the_envelope_ramp_scheduled_on_x29_stays_within_bounds():
    weights = recommended_weights()
    gust, stick = envelope_disturbances(ENVELOPE.steps)
    runs = {}
    for name, law in (("scheduled", schedule_on_hardware(X29, ENVELOPE.grid, DT, **weights)),
                      ("fixed", design_on_hardware(X29, DESIGN_VELOCITY, DT, **weights).law)):
        plant = HardwarePlant(ENVELOPE.start_ft_s, DT, X29, profile=ENVELOPE.profile, seed=2)
        runs[name] = (fly_hardware(plant, law, gust, stick), plant.velocity_ft_s)
    scheduled, velocity = runs["scheduled"]
    assert not scheduled.departed and velocity == ENVELOPE.end_ft_s
    assert scheduled.rate_limited_fraction < RATE_LIMITED_SHARE
    assert runs["fixed"][0].departed


@pytest.fixture(scope="module")
def design_rows():
    """fsw-paper's "designs at 1000 ft/s" table for the combined design and the design made
    on x29: label -> (Figures, the law flown on x29 or None, the row's cells by heading)."""
    out = {}
    paper = FrameLaw.compensated(fixed_law(CASES["both"], DESIGN_VELOCITY), X29, DT)
    made = design_on_hardware(X29, DESIGN_VELOCITY, DT, **recommended_weights()).law
    laws = {f"{CASES['both'].label} on x29, compensated": paper, recommended_label(): made}
    for label, fig in designs(("both",)).items():
        cells = dict(zip(FIGURE_HEAD, _figure_row(label, fig), strict=True))
        out[label] = (fig, laws.get(label), cells)
    return out


def _frame_bending_damping(law: FrameLaw) -> float:
    """-Re(ln z) / |ln z| of the frame loop's root nearest the airframe's bending frequency."""
    arrays = frame_loop_arrays(X29, [DESIGN_VELOCITY], law, DT)
    z = np.linalg.eigvals(frame_closed_loop(arrays)[0])
    log = np.log(z[z.imag > 0])
    i = np.argmin(np.abs(log.imag / arrays.frame - airframe_bending()[1]))
    return float(-log[i].real / abs(log[i]))


def test_the_designs_table_shows_the_flown_loops_bending_root_and_boundaries(design_rows):
    """On x29 the bending damping is the frame loop's (z converted to s), never the paper's
    model's, and every x29 row carries the boundaries searched in its frame loop."""
    ideal = design_rows[f"{CASES['both'].label} on ideal, 1 ms"][2]
    for label, (fig, law, cells) in design_rows.items():
        if law is None:
            continue
        zeta = _frame_bending_damping(law)
        assert fig.bending_damping == pytest.approx(zeta, rel=1e-9), label
        assert cells["bending damping"] == f"{zeta:.4f}"
        assert cells["bending damping"] != ideal["bending damping"], label
        assert "none" not in cells["first instability up (mode) / down, ft/s"], label
        for boundary in (fig.upper, fig.lower):
            v = boundary.velocity
            inside, outside = (v + (DESIGN_VELOCITY - v) * 0.01, v - (DESIGN_VELOCITY - v) * 0.01)
            radius = frame_spectral_radius(frame_loop_arrays(X29, [inside, outside], law, DT))
            assert radius[0] < 1.0 < radius[1], (label, boundary.direction, v, radius)


def test_the_unstable_root_behind_the_delay_bounds_the_multiloop_margin():
    """p and tau come from the airframe and the profile's parts; the design made on x29 keeps
    |T| = |I - S| above e^(p tau) at the servo inputs (the estimate with every lag as delay,
    so also the true delays'), its multiloop disk margin below 1 / (e^(p tau) - 1/2), and
    that limit is below the 6 dB / 45 deg disk: the target is out of reach on x29 at the
    design velocity."""
    bound = delay_bound(X29)
    lam = np.linalg.eigvals(linearize(DESIGN_VELOCITY).A)
    assert bound.unstable_root == pytest.approx(lam.real.max()) and bound.unstable_root > 0
    servo, sensor = X29.servos["canard"], X29.sensor("n_z")
    assert bound.lags == pytest.approx({
        "servo": 1.0 / servo.bandwidth_rad_s, "hold": X29.computer.frame_s / 2,
        "delay": X29.computer.delay_s, "filter": 2 * sensor.damping / sensor.bandwidth_rad_s})
    law = design_on_hardware(X29, DESIGN_VELOCITY, DT, **recommended_weights()).law
    arrays = frame_loop_arrays(X29, [DESIGN_VELOCITY], law, DT)
    S = FrameLoop(arrays).sensitivity(frequency_grid(arrays.frame))[0]
    peak = np.abs(np.linalg.eigvals(np.eye(len(law.surfaces)) - S)).max()
    assert peak >= bound.peak_t() > bound.peak_t(bound.pure_delay) > 1.0
    achieved = frame_margins(arrays).multiloop_disk_margin[0]
    assert achieved <= bound.disk_margin() < REQUIRED_DISK_MARGIN
    assert bound.disk_margin(bound.pure_delay) > REQUIRED_DISK_MARGIN
