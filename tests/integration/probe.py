"""A subscriber process's view of the graph: the test's own node on the DDS backend."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from shark_backend import DurabilityPolicy, Node, QoSProfile, ReliabilityPolicy, message, ros

# What /rosout's writers offer (rcl's rosout profile: reliable, transient local, keep last 1000).
ROSOUT_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Probe:
    """Records what arrives on watched topics (receive wall time, message)."""

    def __init__(self, domain_id: int) -> None:
        ros.init(args=['probe'], domain_id=domain_id)
        self.node = Node('probe')
        self.samples: dict[str, list[tuple[float, Any]]] = defaultdict(list)
        self._publishers: dict[str, Any] = {}

    def watch(self, topic: str, typename: str, qos: QoSProfile | int = 10) -> None:
        def record(msg: Any) -> None:
            self.samples[topic].append((time.monotonic(), msg))
        self.node.create_subscription(message(typename), topic, record, qos)

    def advertise(self, topic: str, typename: str, qos: QoSProfile | int = 10) -> None:
        """Make the publisher on ``topic`` now (a lockstepped graph waits for it), unless it exists."""
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(message(typename), topic, qos)

    def publish(self, topic: str, typename: str, qos: QoSProfile | int = 10, **fields: object) -> None:
        """Publish on ``topic``; its publisher is made on first use, with the QoS given then."""
        self.advertise(topic, typename, qos)
        self._publishers[topic].publish(message(typename)(**fields))

    def subscriber_count(self, topic: str) -> int:
        """Readers matched by this probe's publisher on ``topic`` (made by :meth:`publish`)."""
        return int(self._publishers[topic].get_subscription_count())

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ros.spin_once(self.node, timeout_sec=0.02)

    def spin_until(self, done: Callable[[], bool], timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not done():
            if time.monotonic() > end:
                raise AssertionError(f'timed out after {timeout} s waiting for {what}')
            ros.spin_once(self.node, timeout_sec=0.02)

    def close(self) -> None:
        self.node.destroy_node()
        ros.try_shutdown()


def start_node(module: str, env: dict[str, str], *ros_args: str) -> subprocess.Popen[str]:
    """``python -m module --ros-args ...`` as its own process, output (stderr too) collected."""
    return subprocess.Popen([sys.executable, '-m', module, '--ros-args', *ros_args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop_node(process: subprocess.Popen[str], sig: int = signal.SIGINT) -> str:
    """Send ``sig`` and collect the output; a process that does not end in 15 s is killed."""
    if process.poll() is None:
        process.send_signal(sig)
    try:
        out, _ = process.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        process.kill()
        out, _ = process.communicate()
    return out


def stamp_s(msg: Any) -> float:
    return float(msg.header.stamp.sec) + float(msg.header.stamp.nanosec) * 1e-9


def pitch_flu(q: Any) -> float:
    """Pitch (rad, nose down positive about FLU +y) of an ENU<-FLU quaternion."""
    return math.asin(max(-1.0, min(1.0, 2.0 * (q.w * q.y - q.z * q.x))))


def write_params(path: Path, **sim: object) -> Path:
    """A node parameter file like config/shark.yaml, with sim_node overrides."""
    document = {
        '/**/sim_node': {'ros__parameters': {'rate_hz': 1000.0, 'real_time': True, 'seed': 7, 'terrain': 'flat',
                                         'seabed_depth': 30.0, 'initial_depth': 10.0, 'joint_state_rate': 50.0, **sim}},
        '/**/gait_node': {'ros__parameters': {'enable': False}},
        '/**/barycenter_node': {'ros__parameters': {'initial_position': 0.0}},
    }
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path
