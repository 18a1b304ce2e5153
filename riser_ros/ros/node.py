"""riser_node: steps the riser Simulator in real time, driven by topics (docs/interfaces.md).

    ros2 run riser_ros riser_node --ros-args --params-file config/riser.yaml

The node translates messages and time; the physics is in :mod:`riser_ros.model`. A timer at
``node.publish_rate`` advances the simulator in whole ``solver.dt`` steps (see
:mod:`riser_ros.model.runs.pacing`) and publishes displacements, bending moments, tension and a
marker; /diagnostics reports the solver health; /clock carries the simulated time unless the
node itself runs on ``use_sim_time``. Inputs are validated (:mod:`riser_ros.ros.messages`,
:mod:`riser_ros.model.solver.input_guard`): a bad message is rejected, logged and counted, and
the last good input stays. Runtime parameter changes are validated before and applied after they
are set (:mod:`riser_ros.ros.node_parameters`).

Over 400 lines: the constructor only wires; the rest are the callbacks of one node (tick,
inputs, outputs, services), which share its pacer, publishers and recording. Messages,
parameters, diagnostics, shutdown and the recording control are modules of their own.
"""

from __future__ import annotations

if __name__ == "__main__":  # run as a program: Ctrl-C during the imports ends it quietly
    from . import startup
    startup.prestart_recorder()   # its imports beside ours

import sys
import time
from typing import Callable

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.serialization import serialize_message
from std_srvs.srv import SetBool, Trigger

from ..model import NonFiniteStateError, Simulator
from ..model.config import NODE_NAME
from ..model.fatigue import FatigueMonitor, FatigueState
from ..model.loads import configured_current
from ..model.runs import Pacer, run_within
from ..model.solver import RejectionCounter, guarded, implausibility
from ..model.viv import VivMonitor, VivState
from ..recording.output_messages import OutputEncoder
from ..recording.recorder_process import NODE_MAX_UNSENT, open_run_recorder
from ..recording.run_recorder import SOURCE_NODE, RunRecorder, run_name
from . import diagnostics as diag
from . import heap_freeze
from . import messages as m
from . import shutdown
from .callback_faults import CallbackFaults, refuse_service
from .interface import create_publisher, create_subscriptions
from .node_parameters import ParameterBridge
from .parameter_service import GuardedParameterService
from .parameters import CURRENT_KEYS
from .recording_control import RecordingControl
from .security import quiet_teardown, security_failure

#: Shortest interval [s] between two repeated warnings.
LOG_THROTTLE = 2.0
#: A node without a tick for this long [s] (or two tick periods and a diagnostics period, if
#: longer) has its pace judged up to now: a stall shows as one.
STALL_S = 1.0


def _time_msg(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class RiserNode(Node):
    """The riser digital twin node; topics, services and parameters as in docs/interfaces.md."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, start_parameter_services=False, **kwargs)
        #: exceptions of every callback: logged and counted, never the end of the node
        self.callback_faults = CallbackFaults(self.get_logger(), self.context.ok)
        self._parameter_service = GuardedParameterService(self, self.callback_faults)
        self._params = ParameterBridge(self)
        self._cfg = self._params.declare()
        # a cold Numba cache: step with numpy at once, switch when a child has compiled it
        self._sim = Simulator(self._cfg, kernel_compile="background")
        self._z = self._sim.riser.z.copy()
        n = self._sim.riser.n_nodes
        nd = self._cfg.node
        self._pacer = Pacer(self._sim.dt, nd.realtime_factor, nd.max_catchup_steps,
                            nd.publish_rate)
        self._steps = diag.StepTimer()
        self._period = diag.Period(sim0=self._sim.time)
        self._pace = diag.PaceWindow()
        self._paced: float | None = None     # the last pace judged [-]
        self._rejections = RejectionCounter()
        self._resets = 0
        self._reset_cause: str | None = None
        self._reset_requests = 0      # ~/reset calls [-]
        self._changes = 0             # inputs and parameter changes applied [-]
        self._last_reset: tuple[float, int] | None = None
        self._paused = False
        self._switch_frozen = False   # the kernel switch's objects frozen (heap_freeze)
        self._input_ns: dict[str, int] = {}
        self._recording = RecordingControl(self._open_recorder, self._elevations_into,
                                           self._now_ns, self.get_logger())
        self._live: RunRecorder | None = None   # the live view: served as recorded
        self._live_latched = False              # the live view has the elevations
        self._use_sim_time = bool(self.get_parameter("use_sim_time").value)

        # the outputs are published as the CDR bytes the recording stores (one encoding)
        self._out = OutputEncoder(self._z, self._cfg.riser.outer_diameter, self._params.frame_id)
        self._fatigue = (FatigueMonitor(self._cfg, n, start=self._sim.time)
                         if self._cfg.fatigue.enabled else None)
        self._fatigue_state: FatigueState | None = None
        self._viv = (VivMonitor(self._cfg, self._sim.riser, start=self._sim.time)
                     if self._cfg.viv.monitor_enabled else None)
        self._viv_state: VivState | None = None
        self._pub_disp = create_publisher(self, "displacements")
        self._pub_moment = create_publisher(self, "bending_moments")
        self._pub_tension = create_publisher(self, "tension")
        self._pub_fatigue = (create_publisher(self, "fatigue") if self._fatigue is not None
                             else None)
        self._pub_viv = create_publisher(self, "viv_state") if self._viv is not None else None
        self._pub_marker = create_publisher(self, "riser_marker")
        self._pub_elev = create_publisher(self, "node_elevations")
        self._pub_diag = create_publisher(self, "/diagnostics")
        self._pub_clock = None
        self._update_clock_publisher()
        self._pub_of = {"displacements": self._pub_disp, "bending_moments": self._pub_moment,
                        "tension": self._pub_tension, "riser_marker": self._pub_marker,
                        "fatigue": self._pub_fatigue, "viv_state": self._pub_viv}

        guard = self.callback_faults.guard
        create_subscriptions(self, guard("subscription", self._input))

        if self._cfg.control.services:   # false: no one on the domain may reset, pause, record
            for srv, name, fn in ((Trigger, "~/reset", self._srv_reset),
                                  (SetBool, "~/pause", self._srv_pause),
                                  (SetBool, "~/record", self._srv_record)):
                self.create_service(srv, name, guard("service", fn, name, refuse_service))

        self._tick_timer = None
        self._diag_timer = None
        self._restart_tick_timer()
        self._restart_diag_timer()
        self._params.watch(self.callback_faults)
        self._msg_elev = m.fill(m.multiarray(n), self._z)

    def begin(self) -> None:
        """Once built (a signal during the build abandons it with nothing begun): start the
        live view (``live.enabled``), publish the (latched) elevations, and start the
        configured recording, here, not on the recording worker, so that the first tick is
        recorded."""
        if self._cfg.live.enabled:
            self._start_live()
        self._emit(self._pub_elev, self._msg_elev)
        if self._cfg.recording.enabled:
            self._recording.start_now()        # the elevations into it and the live view
        elif self._live is not None:
            self._live.write_elevations(self._now_ns())
        self._live_latched = True

    def _elevations_into(self, rec) -> None:
        """The (latched) elevations into a recording that starts and, at its first start, into
        the live view too, with one time (the live view serves what is recorded; it sends
        them to every client that subscribes later)."""
        now = self._now_ns()
        rec.write_elevations(now)
        if self._live is not None and not self._live_latched:
            self._live.write_elevations(now)

    # -- state accessed by the parameter bridge -----------------------------------------------
    @property
    def simulator(self) -> Simulator:
        """The simulator the node steps."""
        return self._sim

    @property
    def config(self):
        """The node's present configuration (a :class:`~riser_ros.model.config.Config`)."""
        return self._cfg

    def on_config_changed(self, old, new, changed: set[str]) -> None:
        """Apply a validated runtime parameter change (from the parameter bridge)."""
        sim = self._sim
        self._cfg = new
        self._changes += 1
        if {"hydro.drag_coefficient", "hydro.added_mass_coefficient"} & changed:
            sim.set_coefficients(drag_coefficient=new.hydro.drag_coefficient,
                                 added_mass_coefficient=new.hydro.added_mass_coefficient)
        if "riser.top_tension" in changed:
            sim.set_top_tension(new.riser.top_tension)
        if {"riser.tension_amplitude", "riser.tension_period"} & changed:
            sim.set_tension_variation(new.riser.tension_amplitude, new.riser.tension_period)
        if "flow.rate" in changed:
            sim.set_flow_rate(new.flow.rate, ramp_time=new.flow.ramp_time)
        if CURRENT_KEYS & changed:
            sim.set_current(configured_current(new, self._z))
        if {"top.offset_x", "top.offset_y"} & changed:
            sim.set_top_offset(new.top.offset_x, new.top.offset_y, new.top.ramp_time)
        if {"node.publish_rate", "node.realtime_factor", "node.max_catchup_steps"} & changed:
            nd = new.node
            self._pacer.configure(nd.realtime_factor, nd.max_catchup_steps, nd.publish_rate)
            self._pace.restart()
            self._paced = None
            self._restart_tick_timer()
        if "node.diagnostics_rate" in changed:
            self._restart_diag_timer()
        if {"node.publish_clock", "use_sim_time"} & changed:
            self._use_sim_time = bool(self.get_parameter("use_sim_time").value)
            self._update_clock_publisher()
        if "marker.frame_id" in changed:
            self._out.frame_id = self._params.frame_id

    # -- timers ---------------------------------------------------------------------------------
    def _restart_tick_timer(self) -> None:
        if self._tick_timer is not None:
            self.destroy_timer(self._tick_timer)
        period = 1.0 / self._cfg.node.publish_rate if self._paused else self._pacer.timer_period()
        self._tick_timer = self.create_timer(
            period, self.callback_faults.guard("timer", self._on_tick, "tick"))

    def _restart_diag_timer(self) -> None:
        if self._diag_timer is not None:
            self.destroy_timer(self._diag_timer)
        self._diag_timer = self.create_timer(
            1.0 / self._cfg.node.diagnostics_rate,
            self.callback_faults.guard("timer", self._on_diagnostics, "diagnostics"))

    def _update_clock_publisher(self) -> None:
        want = self._cfg.node.publish_clock and not self._use_sim_time
        if want and self._pub_clock is None:
            self._pub_clock = create_publisher(self, "/clock")
        elif not want and self._pub_clock is not None:
            self.destroy_publisher(self._pub_clock)
            self._pub_clock = None

    def _on_tick(self) -> None:
        if self._paused:
            return
        started = time.monotonic()
        self._steps.started(started)
        now = self.get_clock().now().nanoseconds
        if now == 0 and not self._pacer.as_fast_as_possible:
            return  # use_sim_time and no /clock yet
        plan = self._pacer.plan(now)
        publish, ran = plan.publish, plan.steps
        if plan.steps:
            t0 = time.perf_counter()
            try:
                with np.errstate(over="ignore", invalid="ignore"):  # reported as a reset
                    # at most one timer period of wall time: the executor stays responsive
                    ran = run_within(self._sim.step, plan.steps, 1.0 / self._cfg.node.publish_rate)
            except NonFiniteStateError as exc:
                self._solver_reset(str(exc))
                return
            self._steps.add(time.perf_counter() - t0, ran)
            if self._sim.kernel_switch_time is not None and not self._switch_frozen:
                self._switch_frozen = True
                heap_freeze.freeze_new()   # the compiled kernel: out of later collections
            if ran < plan.steps:
                self._pacer.unrun(plan.steps - ran)
                publish = not self._pacer.as_fast_as_possible
                if not self._pacer.as_fast_as_possible:
                    self.get_logger().warn(
                        f"overrun: {plan.steps - ran} steps dropped (the tick used its "
                        f"{1e3 / self._cfg.node.publish_rate:.3g} ms)",
                        throttle_duration_sec=LOG_THROTTLE)
        self._pace.tick(started, self._sim.time)
        if plan.dropped:
            self.get_logger().warn(f"overrun: {plan.dropped} steps dropped (more than "
                                   f"node.max_catchup_steps = {self._pacer.max_catchup_steps} "
                                   "owed in one tick)", throttle_duration_sec=LOG_THROTTLE)
        if publish:
            self._publish_outputs()

    def _solver_reset(self, why: str) -> None:
        self._resets += 1
        self._reset_cause = why
        self.get_logger().error(f"{why}: resetting to the static state",
                                throttle_duration_sec=LOG_THROTTLE)
        self._sim.reset()
        self._pacer.restart()

    # -- outputs --------------------------------------------------------------------------------
    def _sim_time_ns(self) -> int:
        return int(round(self._sim.time * 1e9))

    def _stamp_ns(self) -> int:
        """Stamp of the outputs [ns]: the simulated time when the node is the /clock source,
        else the node's ROS time."""
        if self._pub_clock is not None:
            return self._sim_time_ns()
        return self.get_clock().now().nanoseconds

    def _emit(self, pub, msg) -> None:
        """Publish, unless SIGINT/SIGTERM has shut the context down mid-tick (the tick's sample
        is still recorded whole, so every recorded tick has all its topics)."""
        if self.context.ok():
            pub.publish(msg)

    def _publish_outputs(self) -> None:
        sim = self._sim
        disp, moments = sim.displacements, sim.bending_moments
        te, tw = sim.effective_tension, sim.wall_tension
        if not all(map(m.all_finite, (disp, moments, te, tw))):
            self._solver_reset(f"non-finite outputs at t = {sim.time:.6g} s")
            return
        why = implausibility(sim.riser.props, disp, tw, moments)
        if why is not None:
            self._solver_reset(f"{why} at t = {sim.time:.6g} s")
            return
        stamp_ns, sim_ns = self._stamp_ns(), self._sim_time_ns()
        now = self.get_clock().now().nanoseconds  # one log time for the whole sample
        scale = self._params.displacement_scale
        fatigue = self._update_fatigue(tw, moments)
        viv = self._update_viv(disp)
        # /clock is encoded (and recorded) even when not published: replay places the inputs
        # by the simulated time of each tick
        msgs = self._out.encode(disp, moments, te, tw, stamp_ns, scale, sim_ns, fatigue, viv)
        for name, data in msgs:
            pub = self._pub_clock if name == "/clock" else self._pub_of[name]
            if pub is not None:
                self._emit(pub, data)
        # one unit per tick: a signal cannot cut a sample in half
        self._record(lambda rec, _: rec.write_encoded(now, msgs))

    def _update_fatigue(self, wall, moments):
        """Feed the live fatigue count this sample; its update (n, 3) when one is due."""
        if self._fatigue is None:
            return None
        state = self._fatigue.sample(self._sim.time, wall, moments)
        if state is None:
            return None
        self._fatigue_state = state
        return state.as_array()

    def _update_viv(self, disp):
        """Feed the mode monitor this sample; its update (2, 4) when one is due."""
        if self._viv is None:
            return None
        state = self._viv.sample(self._sim.time, disp, self._sim.current)
        if state is None:
            return None
        self._viv_state = state
        return state.as_array()

    def _on_diagnostics(self) -> None:
        now_wall = time.monotonic()
        sim, pacer, per = self._sim, self._pacer, self._period
        wall = max(now_wall - per.wall0, 1e-9)
        stats = self._steps.take()
        dropped = pacer.dropped_total - per.dropped0
        resets = self._resets - per.resets0
        rejected = self._rejections.take_period()
        n_rej = sum(rejected.values())
        now_ns = self.get_clock().now().nanoseconds
        nd = self._cfg.node
        # judged between tick starts (a period may hold no tick); None: no tick to judge yet
        paced = self._pace.take(now_wall, sim.time,
                                max(STALL_S, 2.0 / nd.publish_rate + 1.0 / nd.diagnostics_rate))
        if paced is not None:
            self._paced = paced
        values = {
            "realtime factor achieved": ((sim.time - per.sim0) / wall if self._paced is None
                                         else self._paced),
            "realtime factor target": pacer.realtime_factor,
            "simulated time [s]": sim.time,
            "paused": self._paused,
            "steps in period": int(stats["steps"]),
            "step time mean [us]": stats["mean"], "step time p50 [us]": stats["p50"],
            "step time p99 [us]": stats["p99"], "step time max [us]": stats["max"],
            "longest tick [ms]": stats["tick_max_ms"],
            "longest interval between ticks [ms]": stats["tick_gap_max_ms"],
            "overrun steps in period": dropped, "overrun steps total": pacer.dropped_total,
            "solver resets in period": resets, "solver resets total": self._resets,
            "reset requests total": self._reset_requests,
        }
        for topic in ("current", "current_profile", "flow_rate", "top_tension",
                      "vessel_offset"):
            t = self._input_ns.get(topic)
            values[f"age {topic} [s]"] = "never" if t is None else (now_ns - t) * 1e-9
        values["rejected in period"] = n_rej
        for reason, count in self._rejections.total.items():
            values[f"rejected {reason}"] = count
        top_x, top_y = sim.top_displacement
        values.update({"flow rate [m^3/s]": sim.flow_rate, "top tension [N]": sim.top_tension,
                       "admitted band current [m/s]": sim.band_current_limit(
                           self._cfg.current.z_min, self._cfg.current.z_max),
                       "top displacement x [m]": float(top_x),
                       "top displacement y [m]": float(top_y),
                       "recording": self._recording.state()})
        level = diag.level_of(resets, dropped, n_rej)
        text = diag.summary_message(level, resets, dropped, n_rej, self._reset_cause)
        faults = self.callback_faults
        level, text = diag.add_callback_faults(values, level, text, faults.take_period(),
                                               faults.total, faults.last)
        if not self._paused and not per.first and paced is not None:
            level, text = diag.check_pace(level, text, paced, pacer.realtime_factor)
        if self._fatigue_state is not None:
            level, text = diag.add_fatigue(values, level, text, self._fatigue_state, self._z,
                                           self._cfg.fatigue.warn_life_years)
        if self._viv_state is not None:
            diag.add_viv(values, self._viv_state)
        if self._recording.error is not None:
            level = diag.DiagnosticStatus.ERROR
            stopped = f"recording stopped: {self._recording.error}"
            text = stopped if text == "ok" else f"{text}; {stopped}"
        status = diag.status_array(_time_msg(self._stamp_ns()), level, text, values)
        self._emit(self._pub_diag, status)
        # serialized once: rclpy leaves the CDR padding bytes undefined, and the recording
        # and the live view must hold the same bytes
        data = serialize_message(status)
        self._record(lambda rec, now: rec.write_serialized("/diagnostics", data, now))
        self._period = diag.Period(wall0=now_wall, sim0=sim.time,
                                   dropped0=pacer.dropped_total, resets0=self._resets,
                                   first=False)

    # -- inputs ---------------------------------------------------------------------------------
    def _input(self, topic: str, msg) -> None:
        """Validate and apply an input (the last good one stays if it is refused), record it."""
        def reject(reason: str, text: str) -> None:
            self._rejections.count(reason)
            self.get_logger().warn(f"rejected {topic} ({reason}): {text}; keeping the last "
                                   "good input", throttle_duration_sec=LOG_THROTTLE)
        c = self._cfg   # the live runtime parameters, not the simulator's start-up config
        band = (c.current.z_min, c.current.z_max)
        if guarded(lambda: m.apply_input(self._sim, topic, msg, band, c.flow.ramp_time,
                                         c.current.profile_interpolation, c.top.ramp_time),
                   reject):
            self._input_ns[topic] = self.get_clock().now().nanoseconds
            self._changes += 1
        # every input received, accepted or not, as received (replay re-checks); serialized
        # once, so the recording and the live view hold the same bytes
        data = serialize_message(msg)
        self._record(lambda rec, now: rec.write_serialized(topic, data, now))

    # -- services -------------------------------------------------------------------------------
    def _srv_reset(self, request, response):
        self._reset_requests += 1
        mark = (self._sim.time, self._changes)
        response.success = True
        if mark == self._last_reset:   # no step and no input since: it is the static state
            response.message = (f"already at the static state (reset at simulated time "
                                f"{self._sim.time:.9f} s)")
            return response
        self._sim.reset()
        self._pacer.restart()
        self._publish_outputs()
        self._last_reset = (self._sim.time, self._changes)
        response.message = f"reset to the static state at simulated time {self._sim.time:.9f} s"
        return response

    def _srv_pause(self, request, response):
        if bool(request.data) != self._paused:
            self._paused = bool(request.data)
            self._pacer.resync()
            self._steps.resync()
            self._pace.restart()
            self._paced = None
            self._restart_tick_timer()
        state = "paused" if self._paused else "running"
        response.success = True
        response.message = f"{state} at simulated time {self._sim.time:.9f} s"
        return response

    def _srv_record(self, request, response):
        """Queue a start or a stop and answer at once (:mod:`.recording_control`)."""
        response.success, response.message = self._recording.request(bool(request.data))
        return response

    # -- recording: every recorder call goes through the RecordingControl ---------------------
    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _record(self, write: Callable) -> None:
        """Hand published outputs or a received input to the recorder, if one runs:
        ``write(recorder, now)``, now = the node's ROS time [ns] (the log time of an input at
        reception). A recorder that failed (full disk, ...) is reported in /diagnostics and
        finished off the executor; the node keeps running. The live view (``live.enabled``)
        gets the same call with the same time, so it serves what is recorded."""
        now = self._now_ns()
        if self._live is not None:
            write(self._live, now)
        self._recording.write(write, now)

    def _open_recorder(self):
        """A new recorder in recording.directory (``runs/<name>/<name>_0.mcap``)."""
        ns = self.get_namespace()
        directory = self._cfg.recording.directory
        started = sys.modules.get("riser_ros.ros.startup")   # the executable's, if it ran
        child = started.take_recorder_child() if started is not None else None
        return open_run_recorder(self._cfg, self._z, auto="process", child=child,
                                 name=run_name("riser_node", directory),
                                 namespace=ns if ns.endswith("/") else ns + "/",
                                 source=SOURCE_NODE, frame_id=self._params.frame_id,
                                 max_unsent=NODE_MAX_UNSENT)

    def _start_live(self) -> None:
        """Serve the recorded topics over WebSocket on live.host:live.port (riser_ros.live;
        imported here, so a node without the live view never loads the server)."""
        from ..live import open_live_run
        ns = self.get_namespace()
        try:
            self._live = open_live_run(self._cfg, self._z, name=NODE_NAME,
                                       namespace=ns if ns.endswith("/") else ns + "/",
                                       source=SOURCE_NODE, frame_id=self._params.frame_id)
        except OSError as exc:      # the port taken, ...: the node runs on without it
            self.get_logger().error(f"no live view: {exc}")
            return
        self.get_logger().info(f"live view on {self._live.recorder.url} "
                               "(Foxglove: Open connection)")

    def destroy_node(self) -> None:
        """Finish a running recording and stop the live view, then destroy the node."""
        self._recording.close()
        live, self._live = self._live, None
        if live is not None:
            live.close()
        super().destroy_node()


def make_executor(node: RiserNode) -> Executor:
    """The executor ``node.executor`` names, on the node's context."""
    if node.config.node.executor == "events":
        return EventsExecutor(context=node.context)
    return SingleThreadedExecutor(context=node.context)


def main(args=None) -> int:
    """Entry point of ``riser_node``: 0 when Ctrl-C or SIGTERM stops the running node (its
    recording complete, whatever further signals come), 128 + signal when one came before it
    ran, 1 on a bad configuration or when ROS security is asked for but cannot be used
    (:mod:`.shutdown`, :mod:`.security`)."""
    quiet_teardown()
    try:
        stop = shutdown.init(args)
        with stop.building():    # a signal here abandons the build (nothing begun yet)
            node = RiserNode()
    except shutdown.StartAborted:
        shutdown.finish(None)
        return stop.exit_status
    except (ValueError, TypeError, ParameterException, RuntimeError) as exc:
        text = security_failure(exc, "riser_node")
        if text is None and isinstance(exc, RuntimeError):
            raise
        print(text or f"riser_node: {exc}", file=sys.stderr)
        shutdown.finish(None)
        return 1
    try:
        node.begin()
        return shutdown.spin(node, stop, make_executor(node))
    finally:
        shutdown.finish(node)


if __name__ == "__main__":
    startup.exit_now(main())   # (Python's finalization skipped: nothing left for it)
