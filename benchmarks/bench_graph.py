"""The node graph's speed: sim_node's real-time factor, and setpoint latency next to raw DDS.

    CYCLONEDDS_URI=file://$PWD/src/shark_sim/config/cyclonedds_loopback.xml \\
        .venv/bin/python benchmarks/bench_graph.py

1. sim_node free-running at 1 kHz with every topic published and a subscriber on
   each: sim seconds per wall second, from the slope of /clock.
2. Latency of a tail setpoint from its publish (stamp = send time) to its receipt
   in a paced sim_node (its ~/setpoint_age diagnostic): median and p99, with no
   other subscriber (issue 9's figure, as bench_latency_ab.py measures it), then
   again with a subscriber on every topic, as a recorder would be.
3. Raw cyclonedds ping-pong between two processes on the same loopback, same
   run: half the round trip, median and p99, the floor the backend adds to (issue 9's
   baseline). Both ends poll ``take`` in a loop; a second ping-pong whose ends block in
   a wait set until the sample is there, as a node's spin does, is the floor for a
   receiver that does not burn a core waiting.
4. The simulation core in the same run (``Simulation.advance`` with its outputs built
   but not sent, over the default reef as sim_node has it): sim_node's cost before the
   transport.
5. The bare model in the same run: the simulator's own compiled step
   (``Vehicle.advance``, servo bank and RK4) alone, as a real-time factor: the
   ceiling the node's real-time factor is set beside.

Each figure is printed beside its baseline from the same run, with the ratio and
issue 9's goal, so runs on machines of different speed compare by ratio.
"""

# No `from __future__ import annotations` here: cyclonedds reads the IdlStruct annotations as objects.

import os
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import int64, sequence, uint8
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from shark_backend import Node, message, qos_profile_sensor_data, ros
from shark_description.parameters import load_parameters
from shark_sim import servo
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import Vehicle
from shark_sim.simulation import Simulation, SimulationConfig
from shark_sim.terrain import TerrainSpec

T = TypeVar('T')

DOMAIN = int(os.environ.get('ROS_DOMAIN_ID', '61'))
RELIABLE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))


@dataclass
class Ping(IdlStruct, typename='bench::Ping'):
    """A ping with its sequence number and a payload the size of a JointState setpoint."""

    seq: int64
    payload: sequence[uint8]


def _sim(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, '-m', 'shark_sim.sim_node', '--ros-args', *args],
                            env={**os.environ, 'ROS_DOMAIN_ID': str(DOMAIN)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def subscribe_to_every_topic(node: Node, on_clock: Callable[[Any], None]) -> None:
    """Subscribe ``node`` to /clock (``on_clock``) and to every sensor and state topic of sim_node, as a recorder is."""
    node.create_subscription(message('rosgraph_msgs/msg/Clock'), '/clock', on_clock,
                             qos_profile_sensor_data)  # /clock is best effort
    # Each with sim_node's own QoS: a reliable reader of a best-effort topic would match nothing.
    for topic, typename in (('imu/data', 'sensor_msgs/msg/Imu'), ('imu/mag', 'sensor_msgs/msg/MagneticField'),
                            ('depth/pressure', 'sensor_msgs/msg/FluidPressure'),
                            ('depth/pose', 'geometry_msgs/msg/PoseWithCovarianceStamped'),
                            ('altimeter/range', 'sensor_msgs/msg/Range')):
        node.create_subscription(message(typename), topic, lambda m: None, qos_profile_sensor_data)
    for topic, typename in (('odom', 'nav_msgs/msg/Odometry'), ('joint_states', 'sensor_msgs/msg/JointState'),
                            ('/tf', 'tf2_msgs/msg/TFMessage')):
        node.create_subscription(message(typename), topic, lambda m: None, 10)


def real_time_factor(node: Node, seconds: float = 10.0) -> float:
    """Sim seconds per wall second of a free-running sim_node with subscribers on all topics."""
    clocks: list[tuple[float, float]] = []
    subscribe_to_every_topic(node, lambda m: clocks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)))
    process = _sim('-p', 'real_time:=false')
    try:
        end = time.monotonic() + 60.0
        while len(clocks) < 10 and time.monotonic() < end:
            ros.spin_once(node, timeout_sec=0.05)
        start = len(clocks)
        stop = time.monotonic() + seconds
        while time.monotonic() < stop:
            ros.spin_once(node, timeout_sec=0.01)
    finally:
        process.send_signal(2)
        process.wait(10)
    wall = np.array([c[0] for c in clocks[start:]])
    sim = np.array([c[1] for c in clocks[start:]])
    return float(np.polyfit(wall, sim, 1)[0])


def setpoint_latency(node: Node, count: int = 2000) -> np.ndarray:
    """Ages (s) of tail setpoints on arrival in a paced sim_node."""
    ages: list[float] = []
    node.create_subscription(message('builtin_interfaces/msg/Duration'), '/sim_node/setpoint_age',
                             lambda m: ages.append(m.sec + m.nanosec * 1e-9), 100)
    joint_state = message('sensor_msgs/msg/JointState')
    publisher = node.create_publisher(joint_state, 'tail/setpoint', 10)
    process = _sim('-p', 'publish_setpoint_age:=true')
    try:
        end = time.monotonic() + 60.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < end:
            ros.spin_once(node, timeout_sec=0.05)
        time.sleep(2.0)  # past the node's start-up
        for _ in range(count):
            msg = joint_state(name=['tail_joint_1', 'tail_joint_2', 'tail_joint_3'], position=[0.0] * 3,
                              velocity=[0.0] * 3)
            msg.header.stamp = node.get_clock().now().to_msg()
            publisher.publish(msg)
            ros.spin_once(node, timeout_sec=0.005)
        end = time.monotonic() + 5.0
        while len(ages) < count and time.monotonic() < end:
            ros.spin_once(node, timeout_sec=0.05)
    finally:
        process.send_signal(2)
        process.wait(10)
    return np.array(ages)


def loaded_setpoint_latency(node: Node) -> np.ndarray:
    """:func:`setpoint_latency` with ``node`` also subscribed to every topic, as a recorder is."""
    subscribe_to_every_topic(node, lambda m: None)
    return setpoint_latency(node)


class _Taker:
    """Takes the samples a reader holds: polling in a loop, or blocking in a wait set until there are some."""

    def __init__(self, participant: DomainParticipant, reader: DataReader, blocking: bool, most: int) -> None:
        self._reader = reader
        self._most = most
        self._waitset: WaitSet | None = None
        if blocking:
            self._waitset = WaitSet(participant)
            self._waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))

    def take(self) -> list[Ping]:
        if self._waitset is not None:
            self._waitset.wait(duration(seconds=1))
        return list(self._reader.take(N=self._most))


def echo_child(blocking: bool) -> None:
    participant = DomainParticipant(DOMAIN)
    reader = DataReader(participant, Topic(participant, 'bench_ping', Ping), RELIABLE)
    writer = DataWriter(participant, Topic(participant, 'bench_pong', Ping), RELIABLE)
    taker = _Taker(participant, reader, blocking, 10)
    end = time.monotonic() + 120.0
    while time.monotonic() < end:
        for sample in taker.take():
            if sample.seq < 0:
                return
            writer.write(sample)
        if not blocking:
            time.sleep(0.0)


def raw_ping_pong(count: int = 2000, blocking: bool = False) -> np.ndarray:
    """Half round-trip times (s) of raw cyclonedds between two processes, both ends polling or blocking."""
    child = subprocess.Popen([sys.executable, __file__, '--echo-blocking' if blocking else '--echo'],
                             env={**os.environ, 'ROS_DOMAIN_ID': str(DOMAIN)})
    participant = DomainParticipant(DOMAIN)
    writer = DataWriter(participant, Topic(participant, 'bench_ping', Ping), RELIABLE)
    reader = DataReader(participant, Topic(participant, 'bench_pong', Ping), RELIABLE)
    taker = _Taker(participant, reader, blocking, 1)
    payload = bytes(120)
    end = time.monotonic() + 30.0
    while not writer.get_matched_subscriptions() or not reader.get_matched_publications():
        if time.monotonic() > end:
            raise RuntimeError('echo process never matched')
        time.sleep(0.05)
    halves = []
    for seq in range(count):
        start = time.perf_counter()
        writer.write(Ping(seq, payload))
        while not any(got.seq == seq for got in taker.take()):
            pass
        halves.append((time.perf_counter() - start) / 2)
    writer.write(Ping(-1, b''))
    child.wait(10)
    return np.array(halves)


def bare_model_factor(seconds: float = 20.0) -> float:
    """Sim seconds per wall second of the simulator's compiled step alone (1 kHz, a beating tail)."""
    params = load_parameters()
    state = np.zeros(dyn.N_STATE)
    state[2] = 5.0
    vehicle = Vehicle(params, state=state)
    bank = servo.at_rest(servo.N_BANK)
    lim = servo.bank_limits(params)
    bank = servo.with_setpoint(bank, servo.TAIL, np.array([0.3, 0.4, 0.5]), np.array([1.0, 1.0, 1.0]))
    vehicle.advance(bank, lim, 0.0, 1e-3, 10)  # compile, or load the cache
    steps = round(seconds * 1000)
    start = time.perf_counter()
    vehicle.advance(bank, lim, 0.0, 1e-3, steps)
    return seconds / (time.perf_counter() - start)


def simulation_factor(seconds: float = 20.0) -> float:
    """Sim seconds per wall second of the simulation core (``Simulation.advance``: model, sensors, messages as
    CDR bytes, at 1 kHz with a beating tail, over sim_node's default seabed) with no transport: what sim_node
    costs before DDS."""
    config = SimulationConfig(initial_depth=5.0, terrain=TerrainSpec.from_parameter('reef'))
    sim = Simulation(load_parameters(), config, lambda topic, payload: None)
    sim.set_setpoint(servo.TAIL, np.array([0.3, 0.4, 0.5]), np.array([1.0, 1.0, 1.0]))
    sim.advance(1000)
    start = time.perf_counter()
    sim.advance(round(seconds * 1000))
    return seconds / (time.perf_counter() - start)


def _with_node(name: str, measure: Callable[[Node], T]) -> T:
    node = Node(name)
    try:
        return measure(node)
    finally:
        node.destroy_node()


def main() -> int:
    if sys.argv[1:] in (['--echo'], ['--echo-blocking']):
        echo_child(sys.argv[1] == '--echo-blocking')
        return 0
    ros.init(args=['bench'], domain_id=DOMAIN)
    try:
        # A node of its own for each figure: the subscriptions of one must not load the sim_node of the next.
        rtf = _with_node('bench_graph', real_time_factor)
        ages = _with_node('bench_latency', setpoint_latency)
        loaded = _with_node('bench_latency_loaded', loaded_setpoint_latency)
    finally:
        ros.try_shutdown()
    raw = raw_ping_pong()
    blocked = raw_ping_pong(blocking=True)
    bare = bare_model_factor()
    core = simulation_factor()
    rows = [
        ('sim_node real-time factor, 1 kHz, all topics', f'{rtf:.1f}x', f'bare model {bare:.0f}x',
         f'{rtf / bare:.3f}', '>= 50x'),
        ('simulation core, no transport', f'{core:.0f}x', f'bare model {bare:.0f}x', f'{core / bare:.3f}', ''),
        ('bare model (Vehicle.advance) real-time factor', f'{bare:.0f}x', '', '', '>= 1000x'),
        ('setpoint -> receipt, median', f'{np.median(ages) * 1e3:.3f} ms',
         f'raw ping-pong {np.median(raw) * 1e3:.3f} ms', f'{np.median(ages) / np.median(raw):.2f}', '<= 1.5'),
        ('setpoint -> receipt, p99', f'{np.percentile(ages, 99) * 1e3:.3f} ms',
         f'raw ping-pong {np.percentile(raw, 99) * 1e3:.3f} ms',
         f'{np.percentile(ages, 99) / np.percentile(raw, 99):.2f}', '<= 3'),
        ('setpoint -> receipt, median, all topics subscribed', f'{np.median(loaded) * 1e3:.3f} ms',
         f'raw ping-pong {np.median(raw) * 1e3:.3f} ms', f'{np.median(loaded) / np.median(raw):.2f}', ''),
        ('setpoint -> receipt, p99, all topics subscribed', f'{np.percentile(loaded, 99) * 1e3:.3f} ms',
         f'raw ping-pong {np.percentile(raw, 99) * 1e3:.3f} ms',
         f'{np.percentile(loaded, 99) / np.percentile(raw, 99):.2f}', ''),
        ('setpoint -> receipt, median, vs a blocking floor', f'{np.median(ages) * 1e3:.3f} ms',
         f'blocking ping-pong {np.median(blocked) * 1e3:.3f} ms', f'{np.median(ages) / np.median(blocked):.2f}', ''),
        ('setpoint -> receipt, p99, vs a blocking floor', f'{np.percentile(ages, 99) * 1e3:.3f} ms',
         f'blocking ping-pong {np.percentile(blocked, 99) * 1e3:.3f} ms',
         f'{np.percentile(ages, 99) / np.percentile(blocked, 99):.2f}', ''),
    ]
    print(f'{"figure":48s} {"measured":>10s}  {"baseline, same run":28s} {"ratio":>6s}  goal')
    for figure, measured, baseline, ratio, goal in rows:
        print(f'{figure:48s} {measured:>10s}  {baseline:28s} {ratio:>6s}  {goal}')
    print(f'({len(ages)} and {len(loaded)} setpoint samples, {len(raw)} polling and {len(blocked)} blocking '
          'ping-pongs)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
