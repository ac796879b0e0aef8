"""Building and running the node graph in one process, and recording it with a probe node.

The gust and stick samples come either from the stand-in injector (a Python function of the
sample) or from fsw_gust's gust node (``gust``, configured by its own parameters).

``GraphConfig`` says what to start; ``make_factories`` turns it into node factories for
fsw_plant.contract.runtime.run or for a caller-driven executor; ``run_lockstep`` spins a graph in
this process until the plant's ``duration`` is reached and returns what the probe recorded;
``parameter_problems`` checks a configuration with the nodes' own parameter specs before
anything starts.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from fsw_bringup_scripts.cli import NODES, SIGNALS
from fsw_bringup_scripts.injector import Injection, InjectorNode
from fsw_plant import plant_params
from fsw_plant.contract import topics
from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.contract.runtime import StopFlag, init_context, make_executor, spin_until
from fsw_plant.contract.units import from_si, stamp_ns
from fsw_plant.plant_node import PlantNode
from fsw_sas import sas_params
from fsw_sas.control_law import ControlLaw
from fsw_sas.frame_law import FrameLaw
from fsw_sas.sas_node import SasNode


@dataclass
class GraphConfig:
    """What to run: plant settings (paper's units; ``velocity_profile`` as the plant's
    parameter, [t0, v0, t1, v1, ...] s and ft/s), the hardware profile of the plant and the
    SAS (``fsw_plant.hardware.profiles``; its sensor noise's seed), the SAS's blend time (s;
    None: its default), the SAS's law (a
    ``ControlLaw`` in ``gains.*``, or on a profile a ``FrameLaw`` in ``frame_law.*``, with the
    velocity of its gains, ft/s), an optional injector."""

    velocity_ft_s: float = 1000.0
    velocity_profile: list[float] = field(default_factory=list)
    flexible: bool = True
    dt: float = 0.001
    duration: float = 3.0
    mode: str = "lockstep"
    initial_state: list[float] = field(default_factory=list)
    law: ControlLaw | FrameLaw | None = None
    law_velocity_ft_s: float = 1000.0
    hardware: str = "ideal"
    sensor_seed: int = 0
    blend_time: float | None = None
    injection: Injection | None = None
    lockstep_timeout: float = 1.0
    min_state_subscribers: int = 0
    executor: str = "events"
    scheduler_parameters: dict[str, object] = field(default_factory=dict)
    gust_parameters: dict[str, object] = field(default_factory=dict)

    @property
    def gust_source(self) -> bool:
        """Whether the graph has a /fsw/gust publisher (injector or fsw_gust node)."""
        return self.injection is not None or bool(self.gust_parameters)

    def plant_parameters(self) -> list[Parameter]:
        values: dict[str, object] = {
            "velocity_ft_s": float(self.velocity_ft_s), "flexible": self.flexible,
            "dt": float(self.dt), "duration": float(self.duration), "mode": self.mode,
            "lockstep_timeout": float(self.lockstep_timeout),
            "expect_gust": self.gust_source,
            "min_state_subscribers": int(self.min_state_subscribers),
            "hardware": self.hardware}
        if self.hardware != "ideal":
            values["sensor_seed"] = int(self.sensor_seed)
        if self.velocity_profile:
            values["velocity_profile"] = [float(v) for v in self.velocity_profile]
        if self.initial_state:
            values["initial_state"] = [float(v) for v in self.initial_state]
        return [Parameter(k, value=v) for k, v in values.items()]

    def sas_parameters(self) -> list[Parameter]:
        hardware = [] if self.hardware == "ideal" else [
            Parameter("hardware", value=self.hardware), Parameter("dt", value=float(self.dt))]
        if self.blend_time is not None:
            hardware.append(Parameter("blend_time", value=float(self.blend_time)))
        if self.law is None:
            return hardware
        return [Parameter(k, value=v) for k, v in self.law.parameters().items()] + [
            Parameter("velocity_ft_s", value=float(self.law_velocity_ft_s))] + hardware


NodeFactory = Callable[[Context, StopFlag], Node]


def parameter_problems(config: GraphConfig, nodes: Iterable[str]) -> list[tuple[str, str, str]]:
    """What the named nodes' parameter specs refuse in ``config``, as (node, parameter, reason)
    in the order the parameters are given: a command line checks its values with the nodes'
    own rules before it starts anything (the injector has no parameters)."""
    from fsw_gust.gust_params import SPECS as GUST_SPECS
    from fsw_sas.scheduler_params import SPECS as SCHEDULER_SPECS

    given: dict[str, tuple[Sequence[ParamSpec], list[Parameter]]] = {
        "plant": (plant_params.SPECS, config.plant_parameters()),
        "sas": (sas_params.SPECS, config.sas_parameters()),
        "gust": (GUST_SPECS, [Parameter(k, value=v) for k, v in config.gust_parameters.items()]),
        "scheduler": (SCHEDULER_SPECS, [Parameter(k, value=v) for k, v in
                                          config.scheduler_parameters.items()]),
    }
    problems: list[tuple[str, str, str]] = []
    for node in nodes:
        if node not in given:
            continue
        specs, parameters = given[node]
        by_name = {spec.name: spec for spec in specs}
        for parameter in parameters:
            spec = by_name.get(parameter.name)
            reason = (f"{node} has no parameter {parameter.name}" if spec is None
                      else spec.problem(parameter.value))
            if reason:
                problems.append((node, parameter.name, reason))
    return problems


def make_factories(config: GraphConfig, nodes: tuple[str, ...],
                   local: dict[str, Node] | None = None) -> list[NodeFactory]:
    """Factories for the named nodes (any subset of NODES) configured by ``config``.

    ``local`` (node name -> node) is handed to the scheduler: the nodes of this process, which
    the caller fills as it creates them.
    """
    unknown = set(nodes) - set(NODES)
    if unknown:
        raise ValueError(f"unknown nodes {sorted(unknown)}; choose from {NODES}")
    factories: list[NodeFactory] = []
    if "plant" in nodes:
        factories.append(lambda ctx, stop: PlantNode(
            ctx, stop, parameter_overrides=config.plant_parameters()))
    if "sas" in nodes:
        factories.append(lambda ctx, stop: SasNode(
            ctx, stop, parameter_overrides=config.sas_parameters()))
    if "injector" in nodes:
        injection = config.injection
        if injection is None:
            raise ValueError("the injector node needs config.injection")
        factories.append(lambda ctx, stop: InjectorNode(ctx, injection, config.dt))
    if "gust" in nodes:
        from fsw_gust.gust_node import GustNode
        factories.append(lambda ctx, stop: GustNode(ctx, stop, parameter_overrides=[
            Parameter(k, value=v) for k, v in config.gust_parameters.items()]))
    if "scheduler" in nodes:
        from fsw_sas.scheduler_node import GainSchedulerNode
        factories.append(lambda ctx, stop: GainSchedulerNode(
            ctx, stop, local_nodes=local, parameter_overrides=[
                Parameter(k, value=v) for k, v in config.scheduler_parameters.items()]))
    return factories


class Probe(Node):
    """Records /fsw/state and /fsw/surfaces by sample stamp (values in the paper's units)."""

    def __init__(self, context: Context, name: str = "fsw_probe") -> None:
        super().__init__(name, context=context)
        self.states: dict[int, np.ndarray] = {}
        self.surfaces: dict[int, np.ndarray] = {}
        self.state_names: tuple[str, ...] = ()
        self.surface_names: tuple[str, ...] = ()
        self.create_subscription(JointState, topics.STATE, self._on_state, topics.DATA_QOS)
        self.create_subscription(JointState, topics.SURFACES, self._on_surfaces, topics.DATA_QOS)

    def _on_state(self, msg: JointState) -> None:
        self.state_names = tuple(msg.name)
        self.states[stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)] = from_si(
            msg.name, msg.position)

    def _on_surfaces(self, msg: JointState) -> None:
        self.surface_names = tuple(msg.name)
        self.surfaces[stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)] = from_si(
            msg.name, msg.position)

    def recording(self) -> Recording:
        stamps = sorted(self.states)
        u_stamps = sorted(self.surfaces)
        return Recording(t=np.array(stamps) * 1e-9, x=np.array([self.states[s] for s in stamps]),
                         t_u=np.array(u_stamps) * 1e-9,
                         u=np.array([self.surfaces[s] for s in u_stamps]),
                         states=self.state_names, surfaces=self.surface_names)


@dataclass(frozen=True)
class Recording:
    """States x_k at t (s) and surface commands u_k at t_u (s), the paper's units."""

    t: np.ndarray
    x: np.ndarray
    t_u: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]
    surfaces: tuple[str, ...]


def run_lockstep(config: GraphConfig, nodes: tuple[str, ...] = ("plant", "sas"),
                 context: Context | None = None, wall_timeout: float = 60.0,
                 progress: Callable[[float], None] | None = None,
                 until: Callable[[], bool] | None = None,
                 extra: dict[str, Callable[[Context], Node]] | None = None,
                 ) -> tuple[Recording, dict[str, Node]]:
    """Spin ``nodes`` (plus a Probe) in one executor until the plant finishes.

    Without a plant in ``nodes``, ``until`` says when to stop (the plant runs elsewhere).
    ``extra`` (kind -> factory) adds nodes such as a bag recorder to the same executor; they
    are created before the graph's nodes. ``progress`` is called with the plant's sim time (s)
    every 0.1 s of wall time. Returns the recording and the (destroyed) nodes by kind for
    inspection. SIGINT/SIGTERM in a ``stoppable`` command end the spinning: the graph is torn
    down, then ``Interrupted`` is raised.
    """
    own_context = context is None
    stop = StopFlag()
    # A signal stops the spinning (SIGNALS.deferred), the graph is torn down, then Interrupted.
    with SIGNALS.deferred(lambda: stop.set(by_signal=True)):
        if own_context:
            context = init_context()
        made: dict[str, Node] = {}
        executor = make_executor(config.executor, context)
        try:
            probe = Probe(context)
            made["probe"] = probe
            for kind, make in (extra or {}).items():
                made[kind] = make(context)
            local: dict[str, Node] = {}
            for kind, factory in zip([n for n in NODES if n in nodes],
                                     make_factories(config, nodes, local), strict=True):
                made[kind] = factory(context, stop)
                local[made[kind].get_name()] = made[kind]
            for node in made.values():
                executor.add_node(node)
            plant = made.get("plant")
            done = until or (lambda: plant is not None and plant.protocol.finished)

            def check() -> None:
                if done():
                    stop.set()
                if progress is not None and plant is not None:
                    progress(plant.protocol.t_ns * 1e-9)

            check()
            spin_until(executor, stop, wall_timeout, every=check, shutdown=False)
            SIGNALS.raise_if_received()
            if not done():
                raise TimeoutError(f"graph did not finish within {wall_timeout} s of wall time")
            # Let the last samples reach the probe.
            settle = time.monotonic() + 0.2
            while time.monotonic() < settle:
                executor.spin_once(timeout_sec=0.02)
            return probe.recording(), made
        finally:
            executor.shutdown(timeout_sec=2.0)
            for node in made.values():
                node.destroy_node()
            if own_context and context.ok():
                rclpy.shutdown(context=context)
