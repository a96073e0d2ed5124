"""Two checkouts' sim_node side by side: sim seconds per CPU second, every topic subscribed, runs alternated.

    git worktree add /tmp/before <rev>
    CYCLONEDDS_URI=file://$PWD/src/shark_sim/config/cyclonedds_loopback.xml ROS_DOMAIN_ID=191 \\
        .venv/bin/python benchmarks/bench_sim_node_ab.py /tmp/before . --runs 5

Each run starts a subscriber process on every topic sim_node publishes (this
checkout's, the same for both), then a fresh process that imports the checkout's
packages (``src/<pkg>``), builds its ``SimNode`` free-running at 1 kHz and spins it
in process; after a start delay (discovery) and a second of sim time it counts the
CPU time of that process (all its threads: Cyclone's receive and timed-event
threads too) and of its main thread alone over ``--seconds`` of sim time. On a shared
machine CPU time moves far less with the neighbours' load than wall time does, and
alternating the two checkouts (the order turned about each run) exposes both to the
same load; the ratio within each pair, its median and quartiles, is the figure to
read. The wall-clock factor is printed too, for a quiet machine. Both checkouts must
have the sim_node split (9a12704) or later.

The node spins on the executor its checkout's ``ros.spin`` gives it (``ros.spinning_executor``,
or a SingleThreadedExecutor before it). Run from a shell with ROS 2 Jazzy sourced, both
checkouts run under rclpy (the subscriber too), which is how the executors are compared;
``--no-subscriber`` leaves the subscriber out, for the node alone.
"""

from __future__ import annotations

import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

from ab import checkouts_parser, pythonpath

CHILD = '''
import sys, time
from shark_backend import SingleThreadedExecutor, ros
from shark_sim.sim_node import SimNode
seconds = float(sys.argv[1])
ros.init(args=['sim_node', '--ros-args', '-p', 'real_time:=false', '-p', 'start_delay:=2.0'])
node = SimNode()
choose = getattr(ros, 'spinning_executor', None)
executor = choose([node]) if choose else SingleThreadedExecutor()
executor.add_node(node)
while node.sim_time < 1.0:
    executor.spin_once(timeout_sec=0.01)
cpu, thread, wall, start = time.process_time(), time.thread_time(), time.monotonic(), node.sim_time
while node.sim_time < start + seconds:
    executor.spin_once(timeout_sec=0.01)
sim = node.sim_time - start
print(sim / (time.process_time() - cpu), sim / (time.thread_time() - thread), sim / (time.monotonic() - wall))
executor.shutdown()
node.destroy_node()
ros.try_shutdown()
'''
SUBSCRIBER = '''
import sys, time
from shark_backend import Node, message, qos_profile_sensor_data, ros
ros.init(args=['bench_subscriber'])
node = Node('bench_subscriber')
for topic, typename, qos in (
        ('/clock', 'rosgraph_msgs/msg/Clock', qos_profile_sensor_data),
        ('imu/data', 'sensor_msgs/msg/Imu', qos_profile_sensor_data),
        ('imu/mag', 'sensor_msgs/msg/MagneticField', qos_profile_sensor_data),
        ('depth/pressure', 'sensor_msgs/msg/FluidPressure', qos_profile_sensor_data),
        ('depth/pose', 'geometry_msgs/msg/PoseWithCovarianceStamped', qos_profile_sensor_data),
        ('altimeter/range', 'sensor_msgs/msg/Range', qos_profile_sensor_data),
        ('odom', 'nav_msgs/msg/Odometry', 10), ('joint_states', 'sensor_msgs/msg/JointState', 10),
        ('/tf', 'tf2_msgs/msg/TFMessage', 10), ('battery/state', 'sensor_msgs/msg/BatteryState', 10)):
    node.create_subscription(message(typename), topic, lambda m: None, qos)
end = time.monotonic() + float(sys.argv[1])
try:
    while time.monotonic() < end:
        ros.spin_once(node, timeout_sec=0.05)
except KeyboardInterrupt:
    pass
node.destroy_node()
ros.try_shutdown()
'''


def node_factors(checkout: Path, seconds: float, subscribed: bool = True) -> tuple[float, float, float]:
    """Sim seconds per CPU second (process, main thread) and per wall second of one run of ``checkout``'s sim_node."""
    here = Path(__file__).resolve().parent.parent
    subscriber = subprocess.Popen([sys.executable, '-c', SUBSCRIBER, str(seconds * 2 + 60)],
                                  env={**os.environ, 'PYTHONPATH': pythonpath(here)}, cwd=here) if subscribed else None
    try:
        time.sleep(1.0)
        done = subprocess.run([sys.executable, '-c', CHILD, str(seconds)], env={**os.environ, 'PYTHONPATH': pythonpath(
            checkout)}, cwd=checkout, capture_output=True, text=True, timeout=seconds * 10 + 120, check=True)
    finally:
        if subscriber is not None:
            subscriber.send_signal(signal.SIGINT)
            subscriber.wait(10)
    process, thread, wall = (float(word) for word in done.stdout.split()[-3:])
    return process, thread, wall


def main() -> int:
    parser = checkouts_parser(__doc__, 5)
    parser.add_argument('--seconds', type=float, default=20.0, help='sim seconds timed in each run')
    parser.add_argument('--no-subscriber', action='store_true', help='time the node with nothing subscribed')
    args = parser.parse_args()
    results: dict[str, list[tuple[float, float, float]]] = {'before': [], 'after': []}
    for run in range(args.runs):
        names = list(results) if run % 2 == 0 else list(reversed(results))  # the order turned about each run
        for name in names:
            results[name].append(node_factors(getattr(args, name).resolve(), args.seconds, not args.no_subscriber))
            process, thread, wall = results[name][-1]
            print(f'run {run + 1}/{args.runs} {name}: {process:.1f} sim s per CPU s (main thread {thread:.1f}), '
                  f'{wall:.1f}x wall', flush=True)
    medians = {}
    for name, values in results.items():
        medians[name] = [statistics.median(v[i] for v in values) for i in range(3)]
        runs = ', '.join(f'{v[0]:.0f}' for v in values)
        print(f'{name:6s} median {medians[name][0]:.1f} sim s per CPU s ({runs}); main thread '
              f'{medians[name][1]:.1f}; wall {medians[name][2]:.1f}x')
    ratios = [a / b for a, b in zip(medians['after'], medians['before'], strict=True)]
    print(f'after / before: {ratios[0]:.2f} per CPU s, {ratios[1]:.2f} main thread, {ratios[2]:.2f} wall')
    if args.runs >= 2:
        # Runs seconds apart share the machine's phase, which moves a run's figure by a third within minutes:
        # the ratio within each pair is the steadier figure to read.
        paired = [a[0] / b[0] for a, b in zip(results['after'], results['before'], strict=True)]
        low, _, high = statistics.quantiles(paired, n=4)
        print(f'paired ratio per CPU s: median {statistics.median(paired):.3f} (quartiles {low:.3f}, {high:.3f})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
