"""recorder_node: records every topic of the graph into a rosbag2 MCAP bag.

Without ROS this stands in for ``ros2 bag record -s mcap``. It discovers topics as
writers appear, subscribes to each raw (CDR bytes, no decoding) with the QoS its
writers offer and a deep history so bursts are not lost, and writes each message
with receive time as log time and send time as publish time. On SIGINT it first
takes what has arrived (until nothing has for DRAIN_QUIET_S, at most DRAIN_LIMIT_S),
then closes the bag (summary and metadata.yaml); a bag left by a killed recorder is readable up
to its last complete chunk and ``shark-bag-repair`` makes it whole. A folder that
cannot be written is an error at start; a write that fails (a full disk) is
reported when it happens and ends the recording with a non-zero exit.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from shark_backend import (
    DurabilityPolicy,
    ExternalShutdownException,
    IntegerRange,
    Node,
    ParameterDescriptor,
    QoSProfile,
    ReliabilityPolicy,
    SubscriptionEventCallbacks,
    message,
    request_stop,
    ros,
)
from shark_bag.bag import CHUNK_SIZE, BagWriter, TopicRecord, create_bag, qos_dict
from shark_bag.errors import BagError
from shark_types import rihs01_text, ros2_msgdef, type_hash, typestore

HISTORY_DEPTH = 10_000  # per topic: 100 ms at 100k messages/s, more than a chunk write or a GC pause takes
# rclpy's default event callbacks (a warning on an incompatible QoS or type) are waitables that its executor
# walks on every spin, two a topic. With 20 topics they held the recorder under rclpy below what sim_node sends
# once it spins on the events executor, and it lost messages (shark-sweep's second case). The recorder
# subscribes with each topic's type and the QoS its writers offer; the DDS backend raises no such events.
NO_QOS_EVENTS = SubscriptionEventCallbacks(use_default_callbacks=False)
# Each callback also takes what else waits on its topic (ros.take_waiting): rclpy's SingleThreadedExecutor, which
# the recorder spun on until the seam's Node passed the message info under the events executor too, hands a
# callback one message per pass, and at 0.1 to 0.15 ms a message the recorder took a core of two in the main
# job under rclpy, beside the robot it records (docs/benchmarks.md).
# On SIGINT, what is already in the reader's history is taken before the bag closes: a launcher stops the
# whole graph at once, and a recorder behind its writers (rclpy's executor takes one message a spin) had lost
# the last of them (shark-sweep's bags under rclpy: 0.1 % of the messages, 9 % once sim_node ran faster).
DRAIN_QUIET_S = 0.05  # s with no message: what had arrived is in (a backlog is taken without a pause)
DRAIN_LIMIT_S = 2.0  # s at most, within the launcher's grace of 5 s


def topic_type_hash(typename: str, reported: Iterable[object]) -> str:
    """The RIHS01 string to record for a topic, from the type hashes its writers report.

    rclpy reports a ``TypeHash`` object (``RIHS01_<hex>`` when printed, ``INVALID`` when
    unset), the DDS backend one of the same shape; this is the one place they become
    text. rosbag2's rule (rosbag2_transport's ``type_description_hash_for_topic``): unset
    hashes are skipped and the others must agree, else ``''``. Where no writer reports
    one, the hash of the typestore's definition, the one the bag's schema is written from.
    """
    hashes = {text for text in map(rihs01_text, reported) if text}
    if len(hashes) > 1:
        return ''
    return hashes.pop() if hashes else type_hash(typename)


def default_bag_name() -> str:
    """rosbag2's default: rosbag2_YYYY_MM_DD-HH_MM_SS."""
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


class RecorderNode(Node):
    """Subscribes to what it discovers and writes it all down."""

    def __init__(self) -> None:
        super().__init__('recorder_node')
        self.declare_parameter('output', '', ParameterDescriptor(
            description='bag folder; empty for bags/rosbag2_<date>-<time>'))
        self.declare_parameter('topics', [''], ParameterDescriptor(description='topics to record; [""] for all'))
        self.declare_parameter('chunk_size', CHUNK_SIZE, ParameterDescriptor(
            description='MCAP chunk size, bytes', integer_range=[IntegerRange(from_value=1024, to_value=2**30,
                                                                                step=1)]))
        output = str(self.get_parameter('output').value) or str(Path('bags') / default_bag_name())
        self._wanted = {t for t in self.get_parameter('topics').value if t}
        self.bag: BagWriter = create_bag(Path(output), int(self.get_parameter('chunk_size').value))
        self.failed = False
        self._records: dict[str, TopicRecord] = {}
        self._recorded_subscriptions: dict[str, Any] = {}
        self._unknown: set[str] = set()  # topics of types the typestore lacks, each reported once
        self.create_timer(0.2, self._discover)
        self.get_logger().info(f'recording into {output}')

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._records or topic in self._unknown or (self._wanted and topic not in self._wanted) \
                    or len(types) != 1:
                continue
            if types[0] not in typestore().fielddefs:
                # Without its definition the bag could hold no schema for it; the rest is still recorded.
                self._unknown.add(topic)
                self.get_logger().warning(f'{topic}: not recorded, its type {types[0]} is not in the typestore '
                                          "(Jazzy's common interfaces and shark_interfaces)")
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
            offered = [qos_dict(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
                                i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL, i.qos_profile.depth,
                                i.qos_profile.lifespan.nanoseconds) for i in infos]
            typename = types[0]
            schema = ros2_msgdef(typename)
            hash_text = topic_type_hash(typename, (i.topic_type_hash for i in infos))
            if not hash_text:
                self.get_logger().warning(f'{topic}: its writers report different type hashes; recorded without')
            record = self.bag.add_topic(topic, typename, schema, hash_text, offered)
            self._records[topic] = record
            qos = QoSProfile(depth=HISTORY_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            self._recorded_subscriptions[topic] = self.create_subscription(
                message(typename), topic, self._writer_for(record, topic), qos, event_callbacks=NO_QOS_EVENTS,
                raw=True)

    def _writer_for(self, record: TopicRecord, topic: str) -> Any:
        def write(data: bytes, info: dict[str, int]) -> None:
            if self.failed:
                return
            try:
                waiting = ros.take_waiting(self._recorded_subscriptions[topic], HISTORY_DEPTH)
                for raw, raw_info in [(data, info), *waiting]:
                    self.bag.write(record, raw, raw_info['received_timestamp'], raw_info['source_timestamp'])
            except BagError as err:
                self.failed = True
                self.get_logger().fatal(f'recording stopped: {err}')
                request_stop()
        return write

    def drain(self) -> None:
        """Take what has arrived, until nothing has for DRAIN_QUIET_S (s) or DRAIN_LIMIT_S (s) have passed."""
        now = time.monotonic()
        end, quiet_since, seen = now + DRAIN_LIMIT_S, now, self.bag.message_count()
        while not self.failed and now < end and now - quiet_since < DRAIN_QUIET_S:
            ros.spin_once(self, timeout_sec=0.01)
            now = time.monotonic()
            written = self.bag.message_count()
            if written != seen:
                seen, quiet_since = written, now

    def close(self) -> None:
        """Finish the bag with its summary and metadata.yaml."""
        info = self.bag.close()['rosbag2_bagfile_information']
        self.get_logger().info(f'closed the bag: {info["message_count"]} messages on '
                               f'{len(info["topics_with_message_count"])} topics')


def main(args: list[str] | None = None) -> int:
    """Console entry point; 2 when the bag cannot be created, 1 when writing failed."""
    ros.init(args=args)
    node = None
    status = 0
    try:
        node = RecorderNode()
        try:
            ros.spin(node)
        except KeyboardInterrupt:
            node.drain()  # a second signal ends the drain too
    except BagError as err:
        print(f'recorder_node: {err}', file=sys.stderr)
        status = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            status = status or (1 if node.failed else 0)
            try:
                if not node.failed:
                    node.close()
            except BagError as err:
                print(f'recorder_node: {err}', file=sys.stderr)
                status = 1
            finally:
                node.destroy_node()
        ros.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
