"""The recorder against a live graph: independent readers, exact counts, SIGKILL and repair."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from shark_backend import QoSProfile
from shark_bag.repair import salvage
from shark_sim.launcher import NODES, RECORDER_HEAD_START_S, node_command
from shark_types import type_hash, typestore
from tests.integration.probe import Probe, start_node, stop_node, write_params

pytestmark = pytest.mark.slow
SENT = 40


@pytest.fixture(scope='module')
def graph(dds_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    domain = int(dds_env['ROS_DOMAIN_ID']) + 4
    env = {**dds_env, 'ROS_DOMAIN_ID': str(domain)}
    params = write_params(tmp_path_factory.mktemp('rec') / 'params.yaml')
    sim = start_node('shark_sim.sim_node', env, '--params-file', str(params))
    try:
        yield env
    finally:
        assert 'Traceback' not in stop_node(sim)


@pytest.fixture(scope='module')
def recorded(graph: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp('bags') / 'run'
    recorder = start_node('shark_bag.recorder', graph, '-p', f'output:={bag}')
    try:  # from the recorder's start on: a failing probe must not leave it running
        probe = Probe(int(graph['ROS_DOMAIN_ID']))
        try:
            probe.publish('gait/command', 'shark_interfaces/msg/GaitCommand', frequency=0.0)
            # The recorder discovers the probe's writer and subscribes; then a moment for the match to
            # settle on the recorder's side too, so the first command below is not lost in matching.
            probe.spin_until(lambda: probe.subscriber_count('gait/command') > 0, 30.0, 'the recorder to subscribe')
            probe.spin_for(1.0)
            for i in range(SENT):
                probe.publish('gait/command', 'shark_interfaces/msg/GaitCommand', frequency=i / SENT)
                probe.spin_for(0.02)
            probe.spin_for(1.0)
        finally:
            probe.close()
    finally:
        out = stop_node(recorder)
    assert recorder.returncode == 0, out
    assert 'closed the bag' in out
    return bag


def test_every_topic_with_type_schema_and_qos(recorded: Path) -> None:
    with Reader(recorded) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    for topic, typename in (('/imu/data', 'sensor_msgs/msg/Imu'), ('/odom', 'nav_msgs/msg/Odometry'),
                            ('/tf', 'tf2_msgs/msg/TFMessage'), ('/depth/pressure', 'sensor_msgs/msg/FluidPressure'),
                            ('/altimeter/range', 'sensor_msgs/msg/Range'), ('/rosout', 'rcl_interfaces/msg/Log'),
                            ('/gait/command', 'shark_interfaces/msg/GaitCommand')):
        assert types[topic] == typename
    with (recorded / 'run_0.mcap').open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == 'ros2msg'
            assert schema.name == types[channel.topic]
            assert channel.metadata['topic_type_hash'] == type_hash(schema.name)
            offered = yaml.safe_load(channel.metadata['offered_qos_profiles'])
            assert offered
            assert all(q['history'] == 'keep_last' for q in offered)
        decoded = sum(1 for _ in reader.iter_decoded_messages())
    assert decoded == summary.statistics.message_count


def test_sensor_qos_is_offered_best_effort(recorded: Path) -> None:
    meta = yaml.safe_load((recorded / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert topics['/imu/data']['topic_metadata']['offered_qos_profiles'][0]['reliability'] == 'best_effort'
    assert topics['/odom']['topic_metadata']['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert topics['/tf_static']['topic_metadata']['offered_qos_profiles'][0]['durability'] == 'transient_local'
    assert meta['version'] == 9
    assert meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == ['run_0.mcap']
    assert meta['message_count'] == sum(t['message_count'] for t in topics.values())


def test_counts_equal_what_was_sent_and_times_are_monotonic(recorded: Path) -> None:
    store = typestore()
    sent: list[float] = []
    last: dict[str, int] = {}
    with Reader(recorded) as reader:
        for connection, timestamp, raw in reader.messages():
            assert timestamp >= last.get(connection.topic, 0), connection.topic
            last[connection.topic] = timestamp
            if connection.topic == '/gait/command':
                sent.append(store.deserialize_cdr(raw, connection.msgtype).frequency)
    # Exactly what was sent once the recorder had subscribed (the earlier discovery message is volatile).
    assert sent == [i / SENT for i in range(SENT)]


BURST = 3000


def test_sigint_right_after_a_burst_takes_what_had_arrived(graph: dict[str, str], tmp_path: Path) -> None:
    """The stop comes as the last message is sent: the recorder takes its backlog before it closes the bag."""
    bag = tmp_path / 'burst'
    recorder = start_node('shark_bag.recorder', graph, '-p', f'output:={bag}', '-p', 'topics:=[/burst]')
    try:
        probe = Probe(int(graph['ROS_DOMAIN_ID']))
        try:
            reliable = QoSProfile(depth=BURST)  # reliable, keeping every message until the recorder has it
            probe.advertise('burst', 'std_msgs/msg/Int32', reliable)
            probe.spin_until(lambda: probe.subscriber_count('burst') > 0, 30.0, 'the recorder to subscribe')
            probe.spin_for(1.0)
            for i in range(BURST):
                probe.publish('burst', 'std_msgs/msg/Int32', reliable, data=i)
            recorder.send_signal(signal.SIGINT)
            probe.spin_for(0.5)  # the writer still answers the recorder's acknowledgements
        finally:
            probe.close()
        out, _ = recorder.communicate(timeout=15)  # no second signal, which would cut the recorder short
    finally:
        if recorder.poll() is None:
            stop_node(recorder, signal.SIGKILL)
    assert recorder.returncode == 0, out
    store = typestore()
    with Reader(bag) as reader:
        taken = [store.deserialize_cdr(raw, connection.msgtype).data for connection, _, raw in reader.messages()]
    assert taken == list(range(BURST)), f'{len(taken)} of {BURST} in the bag'


def test_sigkill_leaves_a_readable_bag_and_repair_makes_it_whole(graph: dict[str, str], tmp_path: Path) -> None:
    bag = tmp_path / 'killed'
    recorder = start_node('shark_bag.recorder', graph, '-p', f'output:={bag}', '-p', 'chunk_size:=16384')
    time.sleep(6.0)
    stop_node(recorder, signal.SIGKILL)
    assert not (bag / 'metadata.yaml').exists()
    _, channels, saved = salvage(bag / 'killed_0.mcap')
    assert len(channels) >= 8
    assert len(saved) > 500, 'every complete chunk is readable'
    done = subprocess.run([sys.executable, '-m', 'shark_bag.repair', str(bag)], capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    with Reader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == len(saved)


def test_unwritable_folder_is_a_clear_error(graph: dict[str, str], tmp_path: Path) -> None:
    (tmp_path / 'a_file').write_text('x')
    recorder = start_node('shark_bag.recorder', graph, '-p', f'output:={tmp_path / "a_file" / "bag"}')
    out, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 2
    assert 'cannot create the bag' in out
    assert 'Traceback' not in out


def published(output: str) -> dict[str, int]:
    """The counts a node logs when it is destroyed: ``published: /topic n, ...``."""
    line = output.split('published: ', 1)[1].splitlines()[0]
    return {topic: int(count) for topic, count in (item.rsplit(' ', 1) for item in line.split(', '))}


def test_counts_equal_what_every_node_of_the_graph_published(dds_env: dict[str, str], tmp_path: Path) -> None:
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 8)}
    bag = tmp_path / 'counted'
    params = write_params(tmp_path / 'params.yaml', duration=4.0, start_delay=6.0, max_real_time_factor=4.0)
    recorder = start_node('shark_bag.recorder', env, '-p', f'output:={bag}')
    time.sleep(RECORDER_HEAD_START_S)
    # Free-running in lockstep; the sim holds at t = 0 while the recorder subscribes to every topic and the
    # gait node starts, and the others, on sim time, publish nothing before the clock runs or after it stops.
    nodes = {node.name: subprocess.Popen(node_command(node, params, True), env=env, text=True,
                                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT) for node in NODES}
    outputs: dict[str, str] = {}
    try:
        outputs['sim_node'] = nodes['sim_node'].communicate(timeout=60)[0]
        assert nodes['sim_node'].returncode == 0, outputs['sim_node']
        time.sleep(1.0)  # the last messages reach the recorder
        for name in ('gait_node', 'barycenter_node'):
            outputs[name] = stop_node(nodes[name])
    finally:
        for process in nodes.values():
            process.kill()
        recorded = stop_node(recorder)
    assert recorder.returncode == 0, recorded
    sent = {topic: count for output in outputs.values() for topic, count in published(output).items()}
    assert {'/imu/data', '/odom', '/tf', '/clock', '/depth/pressure', '/tail/setpoint', '/fins/setpoint',
            '/barycenter/state'} <= set(sent)
    assert sent['/clock'] == 400, '4 s of sim time, one clock per 10 ms tick'
    assert sent['/tail/setpoint'] > 100, 'the gait node ran on the clock'
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count'] for t in meta['topics_with_message_count']}
    assert {topic: counts.get(topic, 0) for topic in sent} == sent
