"""Recording at scale: recorder_node through DDS, the analysis reader, and a real hour.

    CYCLONEDDS_URI=file://$PWD/src/shark_sim/config/cyclonedds_loopback.xml \\
        .venv/bin/python benchmarks/bench_record.py [--hour 3600] [--seconds 5]

1. Recorder throughput: one publisher process writes Imu-sized CDR messages,
   reliable with keep-last history (as ROS publishers do, so a reader that falls
   behind loses the oldest), paced to a ladder of rates for ``--seconds`` each,
   first to a subscriber that only takes and counts (the raw Cyclone floor of this
   machine), then to recorder_node. For each rate: messages/s received and how many
   were lost; the sustained rate is the highest with none lost.
2. Reader throughput on that bag: shark-analyze's reader (raw iteration plus the
   numpy column decoder), rosbags' Reader with its deserializer, and raw
   iteration with rosbags and with mcap's reader, in the same run.
3. A real hour: the free-running graph (lockstep, unlimited speed) records
   ``--hour`` s of sim time of a level turn; wall time of the run, the bag's size
   and message count, and the wall time of shark_bag.analyze on it (goal < 30 s).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from shark_backend import Node, QoSProfile, ReliabilityPolicy, message, ros
from shark_backend.dds import messages
from shark_bag.analyze import analyze
from shark_bag.columns import decode_columns
from shark_bag.recorder import HISTORY_DEPTH
from shark_description.parameters import load_parameters

IMU = 'sensor_msgs/msg/Imu'
TOPIC = '/bench/imu'
# The recorder's own history depth on both ends, so the counter is the same reader minus the bag.
QOS = QoSProfile(depth=HISTORY_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
_PUBLISH, _COUNT = '--publish-child', '--count-child'
DECODED = ('header.stamp.sec', 'header.stamp.nanosec', 'orientation.z', 'orientation.w', 'angular_velocity.z')


def imu_bytes() -> bytes:
    msg = messages.message_class(IMU)()
    msg.header.frame_id = 'imu_link'
    msg.linear_acceleration.z = 9.81
    return messages.serialize(msg, IMU)


def publish_child(seconds: float, rate: float) -> None:
    """Wait for a reader, write at ``rate`` messages/s for ``seconds``, print the count."""
    ros.init(args=['bench-publisher'])
    node = Node('bench_publisher')
    publisher = node.create_publisher(message(IMU), TOPIC, QOS)
    deadline = time.monotonic() + 30.0
    while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)  # the recorder subscribes on discovery: let its reader match fully
    data = imu_bytes()
    sent = 0
    begin = time.monotonic()
    while (now := time.monotonic()) < begin + seconds:
        due = int((now - begin) * rate) + 1
        for _ in range(due - sent):
            publisher.publish(data)
        sent = max(sent, due)
        time.sleep(0.0005)
    publisher._writer.wait_for_acks(int(10e9))  # every message delivered before we report
    print(sent, flush=True)
    node.destroy_node()
    ros.try_shutdown()


def count_child() -> None:
    """Take and count raw samples until SIGINT; print count and receive-time span (s)."""
    ros.init(args=['bench-counter'])
    node = Node('bench_counter')
    times: list[int] = []

    def on_message(data: bytes, info: dict[str, int]) -> None:
        times.append(info['received_timestamp'])

    node.create_subscription(message(IMU), TOPIC, on_message, QOS, raw=True)
    with contextlib.suppress(KeyboardInterrupt):
        ros.spin(node)
    span = (times[-1] - times[0]) * 1e-9 if len(times) > 1 else math.nan
    print(len(times), span, flush=True)
    node.destroy_node()
    ros.try_shutdown()


def _publish(seconds: float, rate: float) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, __file__, _PUBLISH, str(seconds), str(rate)], stdout=subprocess.PIPE,
                            text=True)


def _stop(process: subprocess.Popen[str]) -> str:
    process.send_signal(signal.SIGINT)
    out, _ = process.communicate(timeout=60)
    return out


def counter_rate(seconds: float, rate: float) -> tuple[int, int, float]:
    """(sent, received, received per second) with a take-and-count subscriber."""
    counter = subprocess.Popen([sys.executable, __file__, _COUNT], stdout=subprocess.PIPE, text=True)
    try:
        publisher = _publish(seconds, rate)
        sent = int(publisher.communicate(timeout=seconds + 60)[0])
        received, span = _stop(counter).split()
    finally:
        counter.kill()
    return sent, int(received), int(received) / float(span)


def recorder_rate(seconds: float, rate: float, bag: Path) -> tuple[int, int, float]:
    """(sent, in the bag, bagged per second) with recorder_node."""
    recorder = subprocess.Popen([sys.executable, '-m', 'shark_bag.recorder', '--ros-args', '-p', f'output:={bag}',
                                 '-p', f"topics:=['{TOPIC}']"], text=True, stdout=subprocess.DEVNULL)
    try:
        publisher = _publish(seconds, rate)
        sent = int(publisher.communicate(timeout=seconds + 60)[0])
        recorder.send_signal(signal.SIGINT)
        recorder.wait(timeout=60)
    finally:
        recorder.kill()
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    count = int(info['message_count'])
    return sent, count, count / (info['duration']['nanoseconds'] * 1e-9)


def reader_rates(bag: Path) -> dict[str, float]:
    """Messages/s of each way of reading every message of ``bag``."""
    store = messages.typestore()
    rates = {}
    start = time.perf_counter()
    with Reader(bag) as reader:
        raws = [raw for _, _, raw in reader.messages()]
    columns = decode_columns(store, IMU, raws, DECODED)
    rates['ours: rosbags raw iteration + column decode'] = len(columns[DECODED[0]]) / (time.perf_counter() - start)
    start = time.perf_counter()
    with Reader(bag) as reader:
        n = sum(1 for c, _, raw in reader.messages() if store.deserialize_cdr(raw, c.msgtype) is not None)
    rates['rosbags Reader + deserialize_cdr'] = n / (time.perf_counter() - start)
    start = time.perf_counter()
    with Reader(bag) as reader:
        n = sum(1 for _ in reader.messages())
    rates['rosbags Reader, raw'] = n / (time.perf_counter() - start)
    start = time.perf_counter()
    with (bag / f'{bag.name}_0.mcap').open('rb') as stream:
        n = sum(1 for _ in make_reader(stream).iter_messages())
    rates['mcap reader, raw'] = n / (time.perf_counter() - start)
    return rates


def real_hour(seconds: float, folder: Path) -> None:
    """Record ``seconds`` of sim time through the graph, then time the analysis."""
    from shark_bag import sweep  # noqa: PLC0415 - pulls in the launcher; only this part needs it

    params_file = folder / 'hour_params.yaml'
    document = {'sim_node': {'ros__parameters': {
        'rate_hz': 1000.0, 'real_time': False, 'seed': 1, 'terrain': 'flat', 'seabed_depth': 1000.0,
        'initial_depth': 150.0, 'lockstep': True, 'max_real_time_factor': 0.0}}}
    params_file.write_text(yaml.safe_dump(document), encoding='utf-8')
    bag = folder / 'hour'
    ros.init(args=['bench-hour'])
    commander = sweep.Commander()
    start = time.perf_counter()
    try:
        # A level turn (6 deg fins hold the depth within a few metres an hour, inside the pressure sensor's range).
        sweep.run_case(bag, params_file, 1.0, math.radians(8), math.radians(6), seconds, commander,
                       dict(os.environ))
    finally:
        commander.node.destroy_node()
        ros.try_shutdown()
    wall = time.perf_counter() - start
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    size = sum(f.stat().st_size for f in bag.iterdir()) / 2**20
    print(f'real run: {seconds:g} s of sim time recorded in {wall:.0f} s wall ({seconds / wall:.1f}x real time), '
          f'{info["message_count"]:,} messages, {size:,.0f} MiB')
    start = time.perf_counter()
    result = analyze(bag, load_parameters())
    elapsed = time.perf_counter() - start
    truth = result['segments'][-1].get('ground_truth', {})
    speed, yaw_rate = truth.get('mean_speed_m_s', math.nan), truth.get('yaw_rate_deg_s', math.nan)
    print(f'analysis of the real run: {elapsed:.1f} s wall (goal < 30 s); speed {speed:.3f} m/s, '
          f'yaw rate {yaw_rate:.2f} deg/s, radius {truth.get("turning_radius_m", math.nan):.2f} m')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=5.0, help='wall seconds of publishing per recorder run')
    parser.add_argument('--hour', type=float, default=3600.0, help='sim seconds of the real run (0: skip it)')
    parser.add_argument('--rates', type=float, nargs='+', default=[25e3, 50e3, 75e3, 100e3, 150e3],
                        help='offered messages/s, ascending')
    args = parser.parse_args()
    sustained = {'counter': 0.0, 'recorder': 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in args.rates:
            sent, received, got = counter_rate(args.seconds, rate)
            print(f'offered {rate:,.0f}/s: DDS take-and-count subscriber {got:,.0f} messages/s, '
                  f'lost {sent - received:,} of {sent:,}')
            if received == sent:
                sustained['counter'] = rate
            bag = Path(tmp) / f'throughput_{rate:.0f}'
            sent, bagged, got = recorder_rate(args.seconds, rate, bag)
            print(f'offered {rate:,.0f}/s: recorder_node {got:,.0f} messages/s into the bag, '
                  f'lost {sent - bagged:,} of {sent:,}')
            if bagged == sent:
                sustained['recorder'] = rate
        print(f'sustained without loss: recorder_node {sustained["recorder"]:,.0f} messages/s (goal >= 50,000), '
              f'take-and-count subscriber {sustained["counter"]:,.0f} messages/s')
        for name, value in reader_rates(bag).items():
            print(f'reader, {name}: {value:,.0f} messages/s')
        if args.hour > 0:
            real_hour(args.hour, Path(tmp))
    return 0


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == _PUBLISH:
        publish_child(float(sys.argv[2]), float(sys.argv[3]))
    elif len(sys.argv) > 1 and sys.argv[1] == _COUNT:
        count_child()
    else:
        raise SystemExit(main())
