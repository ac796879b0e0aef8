"""The SAS's law on a hardware profile (pure, no ROS): which law its parameters make, the law's
own state, frame stamps and the check of a blend between frame laws.

The SAS flies a ``Law``: the paper's sampled law (``fsw_sas.control_law.ControlLaw``, hardware
``ideal``), whose state is u_{k-1} (the surfaces held over the last step, which its
feedthrough compensation removes), or the flight computer's ``fsw_sas.frame_law.FrameLaw``
(a hardware profile), whose state is the computer's own s_j (its model of its servos, filters
and the commands on their way), advanced once a frame by the command it issued:

    u_j = K_y y_j + K_s s_j + K_c theta_c,j,   s_{j+1} = A_s s_j + B_s u_j.

Parameters (``law_from_parameters``): on ``ideal`` the ``gains.*`` make the ControlLaw, as
before hardware profiles. On a profile, ``frame_law.K_y`` empty: the ``gains.*`` law flown with
the servo-model compensation, ``FrameLaw.compensated(law, profile, dt)``; ``frame_law.K_y``
set: the frame law of ``gains.surfaces``, ``gains.measurements``, ``gains.description`` and
``frame_law.*`` (``FrameLaw.parameters``; e.g. a design on the hardware pushed by the gain
scheduler), the ``gains.G_*`` and ``gains.feedthrough`` not used.

A new law takes the state of the one before (``carried_state``): u_{k-1} by surface, s by
state label, 0 for what the old law did not have. Frame laws blend only with the same
computer model (``blendable``); ``require_stable_frame_blend`` refuses a blend whose frozen
frame loop on the hardware diverges somewhere on its path faster than fsw_sas.blend's bound
and faster than the law flying now (fraction 0) does there: a law the airspeed has left
behind (the designs on x29 are that sensitive above 1800 ft/s: 10 ft/s off their velocity
their loop diverges) may always blend towards one that flies.
Samples are read at the frame instants only (``off_frame``): stamps that are multiples of
the frame, N = frame / dt plant steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from fsw_plant.contract.checks import Rejection, format_ns
from fsw_plant.hardware.profiles import HardwareProfile
from fsw_plant.model import SURFACES
from fsw_sas.blend import CHECK_FRACTIONS, MAX_DIVERGENCE_PER_S, refuse_beyond
from fsw_sas.control_law import KNOWN_SIGNALS, ControlLaw, LawError
from fsw_sas.frame_law import FrameLaw

#: What the SAS flies.
Law = ControlLaw | FrameLaw
#: The SAS node's parameters of a frame law besides ``gains.surfaces``, ``gains.measurements``
#: and ``gains.description`` (``FrameLaw.parameters``).
FRAME_LAW_PARAMETERS = ("frame_law.K_y", "frame_law.K_c", "frame_law.states", "frame_law.K_s",
                        "frame_law.A_s", "frame_law.B_s")


def law_from_parameters(values: Mapping[str, object], hardware: HardwareProfile,
                        dt: float) -> Law:
    """The law the SAS's parameter values make on ``hardware`` with plant steps of ``dt`` s
    (module doc); LawError naming what is wrong."""
    framed = bool(values.get("frame_law.K_y"))
    if hardware.ideal:
        if framed:
            raise LawError("frame_law.* needs a hardware profile (hardware ideal flies "
                           "gains.*)")
        return ControlLaw.from_parameters(values)
    if not framed:
        return FrameLaw.compensated(ControlLaw.from_parameters(values), hardware, dt)
    surfaces, names = tuple(values["gains.surfaces"]), tuple(values["gains.measurements"])
    unknown = [s for s in surfaces if s not in SURFACES] + [
        y for y in names if y not in KNOWN_SIGNALS]
    if unknown:
        raise LawError(f"unknown names: {', '.join(map(str, unknown))}")
    try:
        return FrameLaw.from_parameters(values)
    except (ValueError, KeyError) as err:
        raise LawError(f"frame law: {err}") from None


def initial_state(law: Law) -> np.ndarray:
    """The law's state before its first sample: surfaces and servos at rest at zero."""
    return law.initial_state if isinstance(law, FrameLaw) else np.zeros(len(law.surfaces))


def carried_state(old: Law, new: Law, state: np.ndarray) -> np.ndarray:
    """``new``'s state carried over from ``old``'s ``state`` (module doc)."""
    if isinstance(old, FrameLaw) != isinstance(new, FrameLaw):
        return initial_state(new)
    before, after = ((old.state_labels, new.state_labels) if isinstance(new, FrameLaw)
                     else (old.surfaces, new.surfaces))
    held = dict(zip(before, np.asarray(state, dtype=float).tolist(), strict=True))
    return np.array([held.get(name, 0.0) for name in after])


def blendable(old: Law, new: Law) -> bool:
    """Whether ``old`` blends into ``new``: the same names, and for frame laws the same
    computer model."""
    if type(old) is not type(new) or (old.surfaces, old.measurements) != (
            new.surfaces, new.measurements):
        return False
    return not isinstance(new, FrameLaw) or (
        old.state_labels == new.state_labels and np.array_equal(old.A_s, new.A_s)
        and np.array_equal(old.B_s, new.B_s))


def off_frame(t_ns: int, frame_ns: int) -> Rejection | None:
    """Why a sample stamped ``t_ns`` is not read by a computer of frame ``frame_ns`` (None
    if it is a frame instant)."""
    if t_ns % frame_ns == 0:
        return None
    return Rejection("malformed", f"stamp {format_ns(t_ns)} s is not a frame instant of the "
                                  f"flight computer (every {format_ns(frame_ns)} s)")


def require_stable_frame_blend(hardware: HardwareProfile, velocity_ft_s: float, old: FrameLaw,
                               new: FrameLaw, dt: float,
                               fractions: np.ndarray = CHECK_FRACTIONS) -> np.ndarray:
    """The frozen frame loop's divergence rate ln|z|max / T (1/s) at each of ``fractions`` of
    the blend from ``old`` to ``new`` on ``hardware`` at ``velocity_ft_s`` ft/s; raises
    BlendRefusedError at the first beyond both fsw_sas.blend.MAX_DIVERGENCE_PER_S and the
    rate of ``old`` (the first fraction)."""
    from fsw_sas.hardware_margins import frame_closed_loop, frame_loop_arrays, frame_plant

    one = frame_loop_arrays(hardware, [velocity_ft_s], old, dt)
    laws = [old.blend(new, s) for s in fractions]
    arrays = replace(one, K_y=np.stack([x.K_y for x in laws]),
                     K_s=np.stack([x.K_s for x in laws]))
    F = frame_closed_loop(arrays, frame_plant(one))
    with np.errstate(divide="ignore"):
        rate = np.log(np.abs(np.linalg.eigvals(F)).max(axis=1)) / arrays.frame
    refuse_beyond(fractions, rate, max(MAX_DIVERGENCE_PER_S, rate[0]),
                  f"frozen frame loop on {hardware.name}", "divergence")
    return rate
