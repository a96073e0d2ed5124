"""mission_node: the default mission (cruise, turn, dive, surface) and its summary.

With ``excite:=true`` it runs the excitation mission instead
(:data:`shark_sim.excitation.EXCITATION`: frequency steps, offset doublets, fin and
weight steps), whose recording ``shark-identify`` fits the model's coefficients to.

Commands the gait and the barycenter weight phase by phase on ROS time, watches
ground-truth odometry and the depth meter, prints a summary of each phase, then
ends (the launcher then stops the graph). Commands go out only once both command
topics have a subscriber, so whatever order the processes start in, no phase runs
on a command that nobody received; the summary marks a phase that never started
as not run.

The schedule is fixed in ROS time: the first phase starts ``start_delay`` s after
the node's start (on sim time: after sim time 0, whenever the node came up), each
next one when the last one's duration is over, and each phase's commands carry its
start in their stamp and go out one phase ahead (the first ones as soon as the
subscribers are there), so the controllers apply them at that instant
(``shark_control.commands``) and a free run is the same run whatever the mission
node's own timing. Only a mission that comes up after its first phase was due
starts it late (at once) and says so. Speeds and depths are taken by their
messages' stamps, so the summary too is the same in every run.
"""

from __future__ import annotations

import math
import sys
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shark_backend import (
    FloatingPointRange,
    Node,
    ParameterDescriptor,
    Time,
    message,
    qos_profile_sensor_data,
    request_stop,
    run_node,
)
from shark_control.commands import COMMAND_QOS
from shark_description.errors import ParameterError
from shark_description.parameters import SharkParameters, load_parameters
from shark_sim.excitation import EXCITATION

GaitCommand = message('shark_interfaces/msg/GaitCommand')
BarycenterCommand = message('shark_interfaces/msg/BarycenterCommand')
Odometry = message('nav_msgs/msg/Odometry')
PoseWithCovarianceStamped = message('geometry_msgs/msg/PoseWithCovarianceStamped')


@dataclass
class Phase:
    """One leg of the mission: its commands for ``duration`` s, and what it saw."""

    name: str
    duration: float
    frequency: float
    offset_deg: float = 0.0
    fin_deg: float = 0.0
    weight: float = 0.0
    started: bool = False
    speeds: list[float] = field(default_factory=list)
    yaw_rates: list[float] = field(default_factory=list)
    depths: list[float] = field(default_factory=list)


@dataclass(frozen=True)
class Figures:
    """A phase's summary figures: mean speed (m/s) and yaw rate (deg/s, REP-103: port positive), depth change (m)."""

    speed: float
    yaw_rate: float
    depth_change: float


# Speeds and yaw rates are averaged from this long after a phase's start (s).
SETTLE = 5.0
# The simulator's initial_depth in its params file (config/shark.yaml of shark_sim), m.
MODEL_INITIAL_DEPTH = 5.0

# Cruise and turn hold depth with the fins at their zero-lift angle, -C_L(0)/C_L' = 5.6 deg.
TRIM_DEG = 5.6
DEFAULT_MISSION = (
    Phase('cruise', 25.0, 1.2, fin_deg=TRIM_DEG),
    Phase('turn', 20.0, 1.2, offset_deg=10.0, fin_deg=TRIM_DEG),
    Phase('dive', 20.0, 1.0, fin_deg=20.0, weight=0.03),
    Phase('surface', 25.0, 1.0, fin_deg=-20.0, weight=-0.03),
)


class MissionNode(Node):
    """Runs the phases in order on the node's clock."""

    def __init__(self) -> None:
        super().__init__('mission_node')
        self.declare_parameter('duration_scale', 1.0, ParameterDescriptor(
            description='multiplies every phase duration (a short run of the same mission for tests)',
            floating_point_range=[FloatingPointRange(from_value=0.01, to_value=100.0, step=0.0)]))
        self.declare_parameter('excite', False, ParameterDescriptor(
            description='run the excitation mission (frequency steps, offset doublets, fin and weight steps) '
            'for shark-identify instead of the default one'))
        scale = float(self.get_parameter('duration_scale').value)
        legs = EXCITATION if self.get_parameter('excite').value else DEFAULT_MISSION
        self._phases = [Phase(p.name, p.duration * scale, p.frequency, p.offset_deg, p.fin_deg, p.weight)
                        for p in legs]
        self._gait = self.create_publisher(GaitCommand, 'gait/command', COMMAND_QOS)
        self._weight = self.create_publisher(BarycenterCommand, 'barycenter/command', COMMAND_QOS)
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self.create_subscription(PoseWithCovarianceStamped, 'depth/pose', self._on_depth, qos_profile_sensor_data)
        self.declare_parameter('model_initial_depth', MODEL_INITIAL_DEPTH, ParameterDescriptor(
            description="the simulator's initial depth, m, for the batch model's figures beside the measured ones",
            floating_point_range=[FloatingPointRange(from_value=0.5, to_value=100.0, step=0.0)]))
        self.declare_parameter('start_delay', 3.0, ParameterDescriptor(
            description='ROS time to wait before the first phase, s (lets subscribers such as a recorder match)',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=600.0, step=0.0)]))
        self._start_delay = float(self.get_parameter('start_delay').value)
        self._model_depth = float(self.get_parameter('model_initial_depth').value)
        # Phase starts (ROS time, ns; the last entry is the end), fixed at the first tick.
        self._starts: list[int] = []
        self._sent = 0  # phases whose commands went out (the end's disable included, as one more)
        self._waiting_logged = False
        # The batch model's figures for the same schedule, computed beside the run; the summary waits for
        # them, ticking, never blocking. Loading numba and the kernel takes about a second: started now,
        # while the graph's other processes import and discover, not once the run competes for the cores.
        self._model: list[Figures] | None = None
        self._model_thread = threading.Thread(target=self._compute_model, name='mission-model', daemon=True)
        self._model_thread.start()
        self.create_timer(0.1, self._tick)

    def _compute_model(self) -> None:
        try:
            self._model = model_figures(self._phases, self._start_delay, load_parameters(), self._model_depth)
        except (ParameterError, ValueError, OSError) as err:  # the summary still prints the measured figures
            self.get_logger().warning(f'no model figures for the summary: {err}')

    def _now_ns(self) -> int:
        return int(self.get_clock().now().nanoseconds)

    def _phase_at(self, stamp: Any) -> tuple[Phase, float] | None:
        """The phase running at ``stamp`` (a message's) and how long it has run, s; None outside them."""
        t = Time.from_msg(stamp).nanoseconds
        for phase, start, end in zip(self._phases, self._starts, self._starts[1:], strict=False):
            if phase.started and start <= t < end:
                return phase, (t - start) / 1e9
        return None

    def _on_odom(self, msg: Any) -> None:
        running = self._phase_at(msg.header.stamp)
        if running is not None and running[1] > SETTLE:
            twist = msg.twist.twist
            running[0].speeds.append(math.hypot(twist.linear.x, twist.linear.y))
            running[0].yaw_rates.append(twist.angular.z)

    def _on_depth(self, msg: Any) -> None:
        running = self._phase_at(msg.header.stamp)
        if running is not None:
            running[0].depths.append(-msg.pose.pose.position.z)

    def _commands_have_subscribers(self) -> bool:
        unmatched = [p.topic_name for p in (self._gait, self._weight) if p.get_subscription_count() == 0]
        if unmatched and not self._waiting_logged:
            self.get_logger().info(f'waiting for a subscriber on {", ".join(unmatched)}')
            self._waiting_logged = True
        return not unmatched

    def _plan(self, now: int) -> None:
        """Fix the phase starts: ``start_delay`` after the origin (sim time 0, or this node's first tick)."""
        origin = 0 if self.get_parameter('use_sim_time').value else now
        first = origin + round(self._start_delay * 1e9)
        if first < now:
            self.get_logger().warning(f'started {(now - first) / 1e9:.2f} s after the first phase was due; '
                                      'starting it now')
            first = now
        self._starts = [first]
        for phase in self._phases:
            self._starts.append(self._starts[-1] + round(phase.duration * 1e9))

    def _tick(self) -> None:
        now = self._now_ns()
        if not self._starts:
            self._plan(now)
        # Each phase's commands go out when the phase before it starts (the first ones at once).
        while self._sent <= len(self._phases) and (self._sent == 0 or now >= self._starts[self._sent - 1]):
            if not self._commands_have_subscribers():
                break
            self._waiting_logged = False
            self._send(self._sent)
            self._sent += 1
        if now >= self._starts[-1] and not self._model_thread.is_alive():  # the model is in (or failed)
            for line in summary(self._phases, self._model):
                print(line, flush=True)
            request_stop()

    def _send(self, index: int) -> None:
        """Send the commands of phase ``index`` (the end's disable past the last), stamped with its start."""
        stamp = Time(nanoseconds=self._starts[index]).to_msg()
        if index == len(self._phases):
            command = GaitCommand(enable=False)
            command.header.stamp = stamp
            self._gait.publish(command)
            return
        phase = self._phases[index]
        phase.started = True
        self.get_logger().info(f'phase {phase.name} from {self._starts[index] / 1e9:g} s: {phase.frequency:g} Hz, '
                               f'offset {phase.offset_deg:g} deg, fins {phase.fin_deg:g} deg, '
                               f'weight {phase.weight:g} m')
        command = GaitCommand(frequency=phase.frequency, offset=math.radians(phase.offset_deg),
                              pectoral_fin_angle=math.radians(phase.fin_deg), enable=True)
        command.header.stamp = stamp  # the controllers apply it then; the analysis lines it up with the sensors
        self._gait.publish(command)
        weight = BarycenterCommand(position=phase.weight)
        weight.header.stamp = stamp
        self._weight.publish(weight)


def model_figures(phases: list[Phase], start_delay: float, params: SharkParameters,
                  initial_depth: float = MODEL_INITIAL_DEPTH) -> list[Figures]:
    """The batch model's figures for each phase of the same schedule, measured the same way.

    One shark through the phases on the graph's actuation (servo frames, servo
    model, the barycenter stepper), after ``start_delay`` s with the gait off, in
    6-DOF with the emulator's formulation: what the node graph should print.
    """
    # numba and the kernel take seconds to import on a loaded machine; the node needs them only here.
    from shark_sim.batch import Leg, simulate_legs  # noqa: PLC0415

    legs = [Leg(start_delay, enable=False)]
    legs += [Leg(p.duration, p.frequency, math.radians(p.offset_deg), math.radians(p.fin_deg), p.weight)
             for p in phases]
    traj = simulate_legs(params, legs, initial_depth)
    x = traj.x[0]
    out = []
    start = start_delay
    for phase in phases:
        end = start + phase.duration
        window = (traj.t > start + SETTLE) & (traj.t < end)
        first, last = np.searchsorted(traj.t, [start, end])
        last = min(int(last), len(traj.t) - 1)
        speed = float(np.mean(np.hypot(x[window, 6], x[window, 7]))) if window.any() else math.nan
        yaw = -math.degrees(float(np.mean(x[window, 11]))) if window.any() else math.nan  # FRD r to FLU
        out.append(Figures(speed, yaw, float(x[last, 2] - x[int(first), 2])))
        start = end
    return out


def summary(phases: list[Phase], model: list[Figures] | None = None) -> list[str]:
    """One line per phase: mean speed and yaw rate after 5 s, depth change; the model's beside each."""
    lines = ['mission summary (speeds and yaw rates after the first 5 s of each phase'
             + ('; the batch model\'s figure for the same phase in brackets):' if model else '):')]
    for i, phase in enumerate(phases):
        if not phase.started:
            lines.append(f'  {phase.name:8s} {phase.duration:5.1f} s  not run: its commands had no subscriber')
            continue
        speed = float(np.mean(phase.speeds)) if phase.speeds else math.nan
        yaw = math.degrees(float(np.mean(phase.yaw_rates))) if phase.yaw_rates else math.nan
        depth = (phase.depths[-1] - phase.depths[0]) if len(phase.depths) > 1 else math.nan
        if model is None:
            lines.append(f'  {phase.name:8s} {phase.duration:5.1f} s  speed {speed:5.2f} m/s  '
                         f'yaw rate {yaw:+6.2f} deg/s  depth change {depth:+6.2f} m')
        else:
            m = model[i]
            lines.append(f'  {phase.name:8s} {phase.duration:5.1f} s  speed {speed:5.2f} m/s ({m.speed:5.2f})  '
                         f'yaw rate {yaw:+6.2f} deg/s ({m.yaw_rate:+6.2f})  '
                         f'depth change {depth:+6.2f} m ({m.depth_change:+6.2f})')
    return lines


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run shark_sim mission_node``)."""
    return run_node(MissionNode, args)


if __name__ == '__main__':
    sys.exit(main())
