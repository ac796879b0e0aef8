"""The gain-scheduler node ``fsw_gain_scheduler``: schedule -> SAS parameters on request.

At start-up it synthesizes a schedule over ``grid_ft_s`` (rigid design through the four
measurements, or with ``flexible_design`` the integrated flexible design through six), or loads
``schedule_file``; ``save_file`` writes the schedule it holds. ``/fsw_gain_scheduler/reload``
(std_srvs/Trigger) interpolates the gains at ``velocity_ft_s`` (ft/s) or, with ``follow``, at
the plant's ``velocity_ft_s`` parameter, and pushes them into ``sas_node`` with
SetParametersAtomically (validated there). The reply names the gain set, velocity and design;
success is false with the reason when the velocity is off the schedule, the synthesis failed,
or the SAS rejected the gains.

Blocking on another node's service from inside a service callback deadlocks when both nodes
share this process's executor, so for nodes given in ``local_nodes`` (same process) the same
atomic parameter call is made on the node object; other nodes are reached through their
rcl_interfaces services from a private helper node spun on its own executor.

The pushed parameters include the SAS's ``velocity_ft_s`` (the velocity of the gains, used
there for the frozen-loop check of a blend). ``rho``, ``gamma``, ``beta`` and ``tau_n`` may be
changed at run time (checked in the on-set callback); the next reload synthesizes the schedule
again and, if that fails (e.g. no stabilizing Riccati solution), answers success = false with
the reason and leaves the SAS's gains alone. ``velocity_ft_s`` must lie in the model's envelope
(100-3000 ft/s); a velocity off the schedule's grid is refused at reload. A ``schedule_file``
that cannot be read (corrupt, truncated, mistyped field) stops the node at start-up with one
line naming the file and field.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from rcl_interfaces.srv import GetParameters, SetParametersAtomically
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from std_srvs.srv import Trigger

from fsw_plant.contract import params, topics
from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.contract.runtime import StopFlag, make_executor, node_main
from fsw_plant.model import VELOCITY_RANGE
from fsw_plant.parameters import load_parameters
from fsw_sas.designs import scheduled_law
from fsw_sas.schedule import GainSchedule, synthesize_schedule
from fsw_sas.synthesis import SynthesisError

NODE_NAME = "fsw_gain_scheduler"
SERVICE_TIMEOUT_S = 5.0
WEIGHTS = ("rho", "gamma", "beta", "tau_n", "z_t_dot_weight", "z_t_weight")


@lru_cache(maxsize=1)
def specs() -> tuple[ParamSpec, ...]:
    """The scheduler's parameters (tau_n defaults to the fitted stick time constant)."""
    later = "; a change is synthesized at the next reload"
    return (
        ParamSpec("velocity_ft_s", 1000.0, "schedule velocity (within the model's envelope)",
                  "ft/s", *VELOCITY_RANGE),
        ParamSpec("follow", False, "use the plant's velocity_ft_s parameter instead of "
                  "velocity_ft_s"),
        ParamSpec("grid_ft_s", [600.0 + 100.0 * i for i in range(15)], "velocity grid of the "
                  "synthesized schedule", "ft/s", 1.0, 1e5, read_only=True),
        ParamSpec("flexible_design", False, "design on the flexible model, flown through six "
                  "outputs", read_only=True),
        ParamSpec("rho", 25.0, "control weight rho" + later, above=0.0),
        ParamSpec("gamma", 0.0, "flaperon weight gamma" + later, low=0.0),
        ParamSpec("beta", 1.0, "canard weight beta" + later, low=0.0),
        ParamSpec("tau_n", load_parameters().stick_time_constant, "stick Gauss-Markov time "
                  "constant (default: fitted)" + later, "s", above=0.0),
        ParamSpec("z_t_dot_weight", 0.0, "weight on the wing-tip bending rate Z_T_dot in the "
                  "cost (flexible_design only; 0 = the paper's designs; docs/margins.md "
                  "recommends 0.2 with the flaperon)" + later, low=0.0),
        ParamSpec("z_t_weight", 0.0, "weight on the wing-tip deflection Z_T in the cost "
                  "(flexible_design only)" + later, low=0.0),
        ParamSpec("schedule_file", "", "JSON schedule to load instead of synthesizing",
                  read_only=True),
        ParamSpec("save_file", "", "write the schedule held to this JSON file at start-up",
                  read_only=True),
        ParamSpec("sas_node", "fsw_sas", "SAS node name"),
        ParamSpec("plant_node", "fsw_plant", "plant node name"),
    )


class GainSchedulerNode(Node):
    """Holds a GainSchedule and pushes its gains into the SAS on /fsw_gain_scheduler/reload."""

    def __init__(self, context: Context | None = None, stop: StopFlag | None = None,
                 name: str = NODE_NAME, local_nodes: dict[str, Node] | None = None,
                 **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self._local = local_nodes or {}
        params.declare(self, specs())
        self.schedule: GainSchedule | None = None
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
        self.add_on_set_parameters_callback(params.on_set(specs(), self._together, self._refused))
        self.add_post_set_parameters_callback(self._changed)
        save = self.get_parameter("save_file").value
        if save and self.schedule is not None:
            self.schedule.save(save)
        self._helper = Node(f"{name}_client", context=self.context)
        self._helper_executor = make_executor("single", self.context)
        self._helper_executor.add_node(self._helper)
        self.create_service(Trigger, f"/{name}/{topics.RELOAD_SERVICE}", self._on_reload)

    def _make_schedule(self) -> GainSchedule:
        p = self.get_parameter
        path = p("schedule_file").value
        if path:
            self.source = f"schedule {path}"
            return GainSchedule.load(path)
        grid = np.asarray(p("grid_ft_s").value, dtype=float)
        weights = {k: float(p(k).value) for k in WEIGHTS}
        flexible = bool(p("flexible_design").value)
        self.source = "flexible schedule" if flexible else "rigid schedule"
        return synthesize_schedule(grid, flexible=flexible, **weights)

    def _refused(self, reason: str) -> None:
        self.get_logger().warning(f"rejected parameter change: {reason}")

    def _together(self, changes: dict[str, object]) -> str:
        values = {k: float(self.get_parameter(k).value) for k in ("gamma", "beta")}
        values.update({k: v for k, v in changes.items() if k in values})
        if values["gamma"] == 0.0 and values["beta"] == 0.0:
            return "gamma and beta must not both be 0 (no surface)"
        return ""

    def _changed(self, parameters: list[Parameter]) -> None:
        if any(p.name in WEIGHTS for p in parameters):
            self._stale = True

    def _current_schedule(self) -> GainSchedule:
        """The schedule, synthesized again first if the weights changed (errors raised)."""
        if self._stale and not self.get_parameter("schedule_file").value:
            self.schedule = self._make_schedule()
            self._stale = False
        if self.schedule is None:
            raise ValueError(self.schedule_error)
        return self.schedule

    def _call(self, srv_type, node_name: str, suffix: str, request):
        client = self._helper.create_client(srv_type, f"/{node_name}/{suffix}")
        try:
            if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
                raise TimeoutError(f"/{node_name}/{suffix} is not available")
            future = client.call_async(request)
            self._helper_executor.spin_until_future_complete(future, SERVICE_TIMEOUT_S)
            if not future.done():
                raise TimeoutError(f"/{node_name}/{suffix} did not answer")
            return future.result()
        finally:
            self._helper.destroy_client(client)

    def _velocity(self) -> float:
        if not self.get_parameter("follow").value:
            return float(self.get_parameter("velocity_ft_s").value)
        plant = self.get_parameter("plant_node").value
        if plant in self._local:
            return float(self._local[plant].get_parameter("velocity_ft_s").value)
        reply = self._call(GetParameters, plant, "get_parameters",
                           GetParameters.Request(names=["velocity_ft_s"]))
        return float(parameter_value_to_python(reply.values[0]))

    def _push(self, values: dict[str, object]) -> tuple[bool, str]:
        parameters = params.overrides(values)
        sas = self.get_parameter("sas_node").value
        if sas in self._local:
            result = self._local[sas].set_parameters_atomically(parameters)
        else:
            reply = self._call(SetParametersAtomically, sas, "set_parameters_atomically",
                               SetParametersAtomically.Request(
                                   parameters=[p.to_parameter_msg() for p in parameters]))
            result = reply.result
        return result.successful, result.reason

    def _on_reload(self, _request: Trigger.Request, response: Trigger.Response):
        try:
            schedule = self._current_schedule()
            velocity = self._velocity()
            law = scheduled_law(schedule, velocity, self.source)
            ok, reason = self._push({**law.parameters(), "velocity_ft_s": float(velocity)})
        except (ValueError, SynthesisError, TimeoutError, np.linalg.LinAlgError) as err:
            response.success, response.message = False, str(err)
        else:
            response.success = ok
            response.message = (law.description if ok
                                else f"SAS rejected {law.description}: {reason}")
        if response.success:
            self.get_logger().info(f"reload: {response.message}")
        else:
            self.get_logger().error(f"reload failed: {response.message}")
        return response

    def destroy_node(self) -> None:
        self._helper_executor.shutdown(timeout_sec=1.0)
        self._helper.destroy_node()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run fsw_sas gain_scheduler``."""
    return node_main(lambda ctx, stop: GainSchedulerNode(ctx, stop), NODE_NAME, "gain_scheduler",
                     specs(), args)


if __name__ == "__main__":
    raise SystemExit(main())
