"""The plant protocol's health: the diagnostics' level, message and key/values (no ROS).

``status`` and ``values`` only read. A report interval is explicit: the node calls
``reported()`` after it has published a report, which starts a new interval for the counts
that say WARN once (rejected samples, steps with actuator limits active).
"""

from __future__ import annotations

from fsw_plant.plant_arbiter import SourceArbiter
from fsw_plant.plant_core import GustWatch, PlantCore


class PlantHealth:
    """Reads the core, the gust watch and the arbiter; see the module docstring."""

    def __init__(self, core: PlantCore, gust: GustWatch, arbiter: SourceArbiter) -> None:
        self.core, self.gust, self.arbiter = core, gust, arbiter

    def status(self) -> tuple[str, str]:
        """(level 'ok' | 'warn' | 'error', message) for the diagnostics."""
        core = self.core
        if core.departed:
            return "error", core.departed
        if self.arbiter.ambiguous:
            return "error", self.arbiter.ambiguous
        if core.failsafe_active:
            return "error", f"failsafe {core.settings.failsafe}: {core.timeout_reason}"
        if core.timeouts and not core.recoveries:
            return "error", core.timeout_reason
        if core.rejections.since_report:
            return "warn", core.rejections.summary()
        if core.limited_since_report:
            return "warn", f"actuator limits active on {core.limited_since_report} steps"
        if self.gust.lost:
            return "warn", "no gust source: flying with no gust"
        if core.missed:
            return "warn", f"{core.missed} missed samples"
        return "ok", "finished" if core.finished else "running"

    def reported(self) -> None:
        """A report went out: a new interval for the counts that say WARN once."""
        self.core.rejections.reported()
        self.core.limited_since_report = 0

    def values(self) -> dict[str, object]:
        """Diagnostic key/values of the protocol."""
        core, plant, lat = self.core, self.core.plant, self.core.latencies
        return {
            "mode": core.settings.mode, "hardware": core.hardware_name, "step": core.k,
            "sim_time_s": f"{core.t_ns * 1e-9:.9f}",
            "velocity_ft_s": plant.velocity_ft_s, "flexible": plant.flexible,
            "lockstep_timeouts": core.timeouts, "missed_samples": core.missed,
            "late_samples": core.late, "latency_median_s": f"{lat.percentile(50):.6g}",
            "latency_p99_s": f"{lat.percentile(99):.6g}", "latency_max_s": f"{lat.max:.6g}",
            "latency_count": lat.count,
            "finished": core.finished, "failsafe_active": core.failsafe_active,
            "failsafe_recoveries": len(core.recoveries), "gust_lost": self.gust.lost,
            "gust_losses": self.gust.losses, "departed": core.departed or "no",
            "ambiguous_sources": self.arbiter.ambiguous or "no",
            "limits_enabled": core.limits_active,
            "position_limited_steps": core.position_limited_steps,
            "rate_limited_steps": core.rate_limited_steps,
            **core.rejections.values(),
        }
