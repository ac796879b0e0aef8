"""The gain-scheduler node ``fsw_gain_scheduler``: schedule -> SAS parameters.

At start-up it synthesizes a schedule over ``grid_ft_s`` (rigid design through the four
measurements, or with ``flexible_design`` the integrated flexible design through six), or loads
``schedule_file``; ``save_file`` writes the schedule it holds. It pushes the schedule's gains,
interpolated at a velocity, into ``sas_node`` with SetParametersAtomically (validated there):

- **Following** (``follow``): it subscribes to ``/fsw/airspeed`` and pushes by itself at the
  first airspeed it hears and whenever the airspeed has moved more than
  ``follow_threshold_ft_s`` from the velocity of the last push. A push to a SAS in another
  process is asynchronous (the node keeps taking samples; one push is in flight at a time, and
  when it is answered the latest airspeed is checked again), so the scheduler never holds the
  loop. Each law the SAS flies is on ``/fsw/gain_changes``, stamped with its first sample.
- **On request**: ``/fsw_gain_scheduler/reload`` (std_srvs/Trigger) pushes the gains at
  ``velocity_ft_s`` (ft/s) or, with ``follow``, at the last airspeed heard. The reply names the
  gain set, velocity and design; success is false with the reason when the velocity is off the
  schedule, no airspeed was heard yet, the synthesis failed, or the SAS rejected the gains.

Blocking on another node's service from inside a service callback deadlocks when both nodes
share this process's executor, so for nodes given in ``local_nodes`` (same process) the same
atomic parameter call is made on the node object; for a reload, other nodes are reached through
their rcl_interfaces services from a private helper node spun on its own executor
(``fsw_plant.contract.param_push``).

The pushed parameters include the SAS's ``velocity_ft_s`` (the velocity of the gains, used
there for the frozen-loop check of a blend). ``rho``, ``gamma``, ``beta`` and ``tau_n`` may be
changed at run time (checked in the on-set callback); the next reload synthesizes the schedule
again and, if that fails (e.g. no stabilizing Riccati solution), answers success = false with
the reason and leaves the SAS's gains alone. ``velocity_ft_s`` must lie in the model's envelope
(100-3000 ft/s); a velocity off the schedule's grid is refused at reload. A ``schedule_file``
that cannot be read (corrupt, truncated, mistyped field) stops the node at start-up with one
line naming the file and field. Parameters: ``scheduler_params.SPECS`` (``--help`` lists them).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from fsw_plant.contract import params, topics
from fsw_plant.contract.diagnostics import diagnostic_array
from fsw_plant.contract.param_push import ParameterPush
from fsw_plant.contract.runtime import StopFlag, node_main
from fsw_plant.contract.units import airspeed_from_si
from fsw_plant.contract.wire import VectorReader, WireError
from fsw_sas import scheduler_params
from fsw_sas.follow import FollowRule
from fsw_sas.hardware_design import HardwareSchedule
from fsw_sas.schedule import GainSchedule
from fsw_sas.synthesis import SynthesisError


class GainSchedulerNode(Node):
    """Holds a GainSchedule and pushes its gains into the SAS on /fsw_gain_scheduler/reload."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = scheduler_params.NODE_NAME,
                 local_nodes: dict[str, Node] | None = None, **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        params.declare(self, scheduler_params.SPECS)
        problem = scheduler_params.hardware_problem(params.read_all(self, scheduler_params.SPECS))
        if problem:
            raise ValueError(problem)
        self.schedule: GainSchedule | HardwareSchedule | None = None
        self.schedule_error = ""
        self.source = ""
        self._stale = False
        if self.get_parameter("schedule_file").value:
            self.schedule = self._make_schedule()
        else:
            try:
                self.schedule = self._make_schedule()
            except (SynthesisError, ValueError) as err:
                self.schedule_error = f"no schedule: {err}"
                self.get_logger().error(self.schedule_error)
        self.refusals = params.Refusals(self.get_logger().warning)
        self.add_on_set_parameters_callback(params.on_set(scheduler_params.SPECS, self._together,
                                                          self.refusals))
        self.add_post_set_parameters_callback(self._changed)
        save = self.get_parameter("save_file").value
        if save and self.schedule is not None:
            self.schedule.save(save)
        self._push = ParameterPush(self, local_nodes or {}, scheduler_params.SERVICE_TIMEOUT_S)
        self.create_service(Trigger, topics.service_name(name, topics.RELOAD_SERVICE),
                            self._on_reload)
        self.follow = FollowRule(float(self.get_parameter("follow_threshold_ft_s").value))
        self._airspeed_reader = VectorReader(6)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                               topics.DIAGNOSTICS_DEPTH)
        self.create_timer(1.0, self._publish_diagnostics)
        if self.get_parameter("follow").value:
            self.create_subscription(TwistStamped, topics.AIRSPEED, self._on_airspeed,
                                     topics.AIRSPEED_QOS, raw=True)

    def _make_schedule(self) -> GainSchedule | HardwareSchedule:
        schedule, self.source = scheduler_params.make_schedule(
            params.read_all(self, scheduler_params.SPECS))
        return schedule

    def _together(self, changes: dict[str, object]) -> str:
        values = params.read_all(self, scheduler_params.SPECS)
        return scheduler_params.together({**values, **changes})

    def _changed(self, parameters: list[Parameter]) -> None:
        if any(p.name in scheduler_params.WEIGHTS for p in parameters):
            self._stale = True
        self.follow.update_settings(float(self.get_parameter("follow_threshold_ft_s").value))

    def _current_schedule(self) -> GainSchedule | HardwareSchedule:
        """The schedule, synthesized again first if the weights changed (errors raised)."""
        if self._stale and not self.get_parameter("schedule_file").value:
            self.schedule = self._make_schedule()
            self._stale = False
        if self.schedule is None:
            raise ValueError(self.schedule_error)
        return self.schedule

    def _velocity(self) -> float:
        if not self.get_parameter("follow").value:
            return float(self.get_parameter("velocity_ft_s").value)
        if self.follow.heard_ft_s is None:
            raise ValueError(f"follow: no {topics.AIRSPEED} sample heard yet")
        return self.follow.heard_ft_s

    def _gains(self, velocity: float) -> tuple[list[Parameter], str]:
        """The SAS parameters of the schedule's law at ``velocity`` ft/s, and its description
        (errors raised)."""
        law = scheduler_params.scheduled(self._current_schedule(), velocity, self.source,
                                         params.read_all(self, scheduler_params.SPECS))
        return params.overrides({**law.parameters(), "velocity_ft_s": float(velocity)}), \
            law.description

    # -- following -------------------------------------------------------------------------
    def _on_airspeed(self, data: bytes) -> None:
        try:
            sample = self._airspeed_reader.decode(data)
        except WireError as exc:
            self.get_logger().warning(f"rejected {topics.AIRSPEED} malformed: {exc}",
                                      throttle_duration_sec=1.0)
            return
        # The airspeed travels in m/s: back in ft/s it may be one rounding off the plant's
        # (900 -> 899.9999999999999, off a schedule starting at 900); a micro-ft/s is far
        # below any airspeed that matters.
        self._follow_push(self.follow.hear(round(airspeed_from_si(sample.values[0]), 6)))

    def _follow_push(self, velocity: float | None) -> None:
        """Push the schedule's gains at ``velocity`` (None: nothing due), locally at once or
        to the SAS's parameter service without waiting."""
        while velocity is not None:
            try:
                parameters, description = self._gains(velocity)
            except (ValueError, SynthesisError, np.linalg.LinAlgError) as err:
                velocity = self._answered(velocity, False, str(err))
                continue
            sas = self.get_parameter("sas_node").value
            if self._push.is_local(sas):
                ok, reason = self._push.now(sas, parameters)
                velocity = self._answered(velocity, ok, reason or description)
                continue
            if not self._push.ready(sas):
                return self.follow.not_started()
            self.follow.started()
            self._push.send(sas, parameters, lambda ok, reason, v=velocity, d=description:
                            self._follow_push(self._answered(v, ok, reason or d)))
            return None
        return None

    def _answered(self, velocity: float, ok: bool, text: str) -> float | None:
        next_velocity = self.follow.answered(velocity, ok, text)
        if not ok:
            self.get_logger().error(f"push failed {self.follow.last_failure}",
                                    throttle_duration_sec=1.0)
        elif self.follow.pushes == 1:
            self.get_logger().info(f"following {topics.AIRSPEED}: pushed {text}")
        return next_velocity

    def _publish_diagnostics(self) -> None:
        rule = self.follow
        level = "error" if rule.failures else "ok"
        message = (f"last push failed {rule.last_failure}" if rule.failures
                   else f"schedule: {self.source}")
        self._pub_diag.publish(diagnostic_array(self, level, message, {
            "follow": self.get_parameter("follow").value, "pushes": rule.pushes,
            "failed_pushes": rule.failures, "heard_ft_s": rule.heard_ft_s,
            "pushed_ft_s": rule.pushed_ft_s, **self.refusals.values()}))

    # -- on request ------------------------------------------------------------------------
    def _on_reload(self, _request: Trigger.Request, response: Trigger.Response):
        try:
            velocity = self._velocity()
            parameters, description = self._gains(velocity)
            ok, reason = self._push.now(self.get_parameter("sas_node").value, parameters)
        except (ValueError, SynthesisError, TimeoutError, np.linalg.LinAlgError) as err:
            response.success, response.message = False, str(err)
        else:
            response.success = ok
            response.message = (description if ok
                                else f"SAS rejected {description}: {reason}")
        if response.success:
            self.get_logger().info(f"reload: {response.message}")
        else:
            self.get_logger().error(f"reload failed: {response.message}")
        return response

    def destroy_node(self) -> None:
        self._push.destroy()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_sas gain_scheduler``."""
    return node_main(lambda ctx, stop: GainSchedulerNode(ctx, stop), scheduler_params.NODE_NAME,
                     "gain_scheduler", scheduler_params.SPECS, args)


if __name__ == "__main__":
    raise SystemExit(main())
