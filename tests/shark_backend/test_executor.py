"""Several nodes in one process, under either backend: one executor spins them all; run_nodes' lifecycle."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import pytest

from shark_backend import (
    BACKEND,
    DurabilityPolicy,
    Node,
    Parameter,
    QoSProfile,
    SingleThreadedExecutor,
    Time,
    message,
    request_stop,
    ros,
    run_node,
    run_nodes,
)

Int32 = message('std_msgs/msg/Int32')
Int64 = message('std_msgs/msg/Int64')
ClockMsg = message('rosgraph_msgs/msg/Clock')
RELIABLE = QoSProfile(depth=10)
FRAME_NS = 20_000_000  # the followers' timer period, as the servo frames': 50 Hz
FRAMES = 50
# Kept for a reader that matches late: a frame answered before the clock source heard the follower still counts.
ANSWERS = QoSProfile(depth=FRAMES, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Asker(Node):
    """Sends 1, 2, 3, ... each once its previous number has come back plus 1000."""

    def __init__(self) -> None:
        super().__init__('asker')
        self.answers: list[int] = []
        self._out = self.create_publisher(Int32, 'question', RELIABLE)
        self.create_subscription(Int32, 'answer', self._on_answer, RELIABLE)
        self._next = 1
        self._ask = self.create_timer(0.01, self._send)

    def _send(self) -> None:
        if self._out.get_subscription_count() and len(self.answers) == self._next - 1:
            self._out.publish(Int32(data=self._next))
            self._next += 1

    def _on_answer(self, msg: object) -> None:
        self.answers.append(int(msg.data))  # type: ignore[attr-defined]


class Answerer(Node):
    """Answers each number with the number plus 1000."""

    def __init__(self) -> None:
        super().__init__('answerer')
        self.heard: list[int] = []
        self._out = self.create_publisher(Int32, 'answer', RELIABLE)
        self.create_subscription(Int32, 'question', self._on_question, RELIABLE)

    def _on_question(self, msg: object) -> None:
        self.heard.append(int(msg.data))  # type: ignore[attr-defined]
        self._out.publish(Int32(data=int(msg.data) + 1000))  # type: ignore[attr-defined]


def test_one_executor_runs_both_nodes_callbacks(ros_init: Callable[..., None]) -> None:
    ros_init()
    asker, answerer = Asker(), Answerer()
    executor = SingleThreadedExecutor()
    assert executor.add_node(asker)
    assert executor.add_node(answerer)
    assert not executor.add_node(asker), 'a node added twice is spun once'
    deadline = time.monotonic() + 20.0
    while len(asker.answers) < 5 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()
    assert answerer.heard[:5] == [1, 2, 3, 4, 5], 'each question asked once its answer came, in order'
    assert asker.answers[:5] == [1001, 1002, 1003, 1004, 1005]
    answerer.destroy_node()
    asker.destroy_node()


@pytest.mark.parametrize('choose', [lambda nodes: SingleThreadedExecutor(), ros.spinning_executor],
                         ids=['single_threaded', 'spinning_executor'])
def test_spin_with_an_executor_spins_its_other_nodes_too(ros_init: Callable[..., None],
                                                         choose: Callable[[list[Node]], Any]) -> None:
    ros_init()
    answerer = Answerer()
    asker = Asker()
    executor = choose([asker, answerer])  # run_nodes' choice, or the one the caller made
    executor.add_node(answerer)
    asker.create_timer(0.01, lambda: request_stop() if len(asker.answers) >= 3 else None)
    stopper = answerer.create_timer(20.0, request_stop)  # bounds the test if the answers never come
    ros.spin(asker, executor)
    executor.shutdown()
    assert asker.answers[:3] == [1001, 1002, 1003]
    answerer.destroy_timer(stopper)
    answerer.destroy_node()
    asker.destroy_node()


def test_spin_once_with_an_executor_adds_the_node_for_that_call_only(ros_init: Callable[..., None]) -> None:
    ros_init()
    answerer, asker = Answerer(), Asker()
    executor = SingleThreadedExecutor()
    executor.add_node(answerer)
    deadline = time.monotonic() + 20.0
    while len(asker.answers) < 2 and time.monotonic() < deadline:
        ros.spin_once(asker, executor=executor, timeout_sec=0.05)
    assert asker.answers[:2] == [1001, 1002], "the executor's own node answered within the same calls"
    assert executor.get_nodes() == [answerer], 'as rclpy.spin_once: the node is removed again'
    executor.shutdown()
    asker.destroy_node()
    answerer.destroy_node()


def test_run_nodes_builds_in_order_and_destroys_last_to_first(dds_env: dict[str, str]) -> None:
    events: list[str] = []

    def recorded(kind: type[Node]) -> Callable[[], Node]:
        class Recorded(kind):  # type: ignore[misc, valid-type]
            def destroy_node(self) -> None:
                events.append(f'destroy {self.get_name()} ok={ros.ok()}')
                super().destroy_node()

        def build() -> Node:
            node = Recorded()
            events.append(f'built {node.get_name()}')
            return node
        return build

    class StoppingAsker(Asker):
        def _on_answer(self, msg: object) -> None:
            super()._on_answer(msg)
            if len(self.answers) == 3:
                request_stop()  # from one node's callback: the whole process's spin ends

    assert run_nodes([recorded(StoppingAsker), recorded(Answerer)], ['test', '--ros-args']) == 0
    assert events == ['built asker', 'built answerer', 'destroy answerer ok=True', 'destroy asker ok=True']
    assert not ros.ok(), 'the context is shut down after the nodes'


def backlog(count: int, callback: Callable[..., None], raw: bool = False) -> tuple[Node, Node, Any]:
    """A sender and a receiver of ``count`` numbers (0, 1, ...) on 'backlog', sent once matched and not yet
    taken: the two nodes and the receiver's subscription, which calls ``callback``."""
    sender, receiver = Node('sender'), Node('receiver')
    out = sender.create_publisher(Int32, 'backlog', QoSProfile(depth=100))
    subscription = receiver.create_subscription(Int32, 'backlog', callback, QoSProfile(depth=100), raw=raw)
    deadline = time.monotonic() + 20.0
    while out.get_subscription_count() == 0 and time.monotonic() < deadline:
        ros.spin_once(sender, timeout_sec=0.05)
    for k in range(count):
        out.publish(Int32(data=k))
    return sender, receiver, subscription


@pytest.mark.parametrize('raw', [False, True], ids=['messages', 'raw'])
@pytest.mark.parametrize('own_executor', [False, True], ids=['spin_once', 'spinning_executor'])
def test_a_callback_takes_the_backlog_waiting_on_its_topic(ros_init: Callable[..., None], raw: bool,
                                                            own_executor: bool) -> None:
    ros_init()
    taken: list[tuple[Any, dict[str, int]]] = []
    per_call: list[int] = []

    def on_message(msg: Any, info: dict[str, int]) -> None:
        more = ros.take_waiting(subscription, 5)
        per_call.append(1 + len(more))
        taken.extend([(msg, info), *more])

    sender, receiver, subscription = backlog(50, on_message, raw)
    executor = ros.spinning_executor([receiver]) if own_executor else None  # as ros.spin and run_nodes pick it
    if executor is not None:
        executor.add_node(receiver)
    deadline = time.monotonic() + 20.0
    while len(taken) < 50 and time.monotonic() < deadline:
        if executor is None:
            ros.spin_once(receiver, timeout_sec=0.05)
        else:
            executor.spin_once(timeout_sec=0.05)
    if executor is not None:
        executor.shutdown()
    values = [int.from_bytes(msg[4:8], 'little') if raw else int(msg.data) for msg, _ in taken]
    assert values == list(range(50)), 'the backlog once, in order, the callback\'s own message first'
    assert all(0 < info['source_timestamp'] <= info['received_timestamp'] for _, info in taken)
    assert max(per_call) <= 6, 'at most the limit beside the message the callback was given'
    assert ros.take_waiting(subscription, 5) == [], 'nothing left'
    receiver.destroy_node()
    sender.destroy_node()


def test_take_waiting_takes_at_most_its_limit_and_keeps_the_rest(ros_init: Callable[..., None]) -> None:
    ros_init()
    sender, receiver, subscription = backlog(12, lambda msg: None)
    deadline = time.monotonic() + 20.0
    batches: list[list[int]] = []
    while sum(map(len, batches)) < 12 and time.monotonic() < deadline:
        batch = [int(msg.data) for msg, _ in ros.take_waiting(subscription, 5)]
        if batch:
            batches.append(batch)
    assert [k for batch in batches for k in batch] == list(range(12))
    assert all(len(batch) <= 5 for batch in batches)
    receiver.destroy_node()
    sender.destroy_node()


class ClockSource(Node):
    """/clock as sim_node free-running in lockstep publishes it: two ticks of 10 ms a callback, held at each frame
    (FRAME_NS) until the follower has answered the frame on 'frame_done'; it starts once the follower is there
    both ways, and stops the process once every frame is answered."""

    def __init__(self) -> None:
        super().__init__('clock_source')
        self.now_ns = 0
        self._answered: list[int] = []
        self._out = self.create_publisher(ClockMsg, '/clock', QoSProfile(depth=1))
        self._done = self.create_subscription(Int64, 'frame_done', lambda msg: self._answered.append(int(msg.data)),
                                              ANSWERS)
        self.create_timer(0.001, self._tick)

    def _tick(self) -> None:
        if self._answered[-1:] == [FRAMES * FRAME_NS]:
            request_stop()
        held = self.now_ns % FRAME_NS == 0 and self.now_ns > 0 and self._answered[-1:] != [self.now_ns]
        if held or self.now_ns >= FRAMES * FRAME_NS or not (self._out.get_subscription_count()
                                                            and self._done.get_publisher_count()):
            return
        for _ in range(2):
            self.now_ns += FRAME_NS // 2
            self._out.publish(ClockMsg(clock=Time(nanoseconds=self.now_ns).to_msg()))


def sim_time_follower() -> tuple[Node, list[int]]:
    """A node on sim time whose timer notes the sim time (ns) of each of its calls, and answers it on
    'frame_done'."""
    follower = Node('follower')
    follower.set_parameters([Parameter('use_sim_time', value=True)])
    calls: list[int] = []
    done = follower.create_publisher(Int64, 'frame_done', ANSWERS)

    def call() -> None:
        calls.append(follower.get_clock().now().nanoseconds)
        done.publish(Int64(data=calls[-1]))
    follower.create_timer(FRAME_NS * 1e-9, call)
    return follower, calls


def follow(executor: Any, calls: list[int]) -> None:
    """Spin ``executor`` until the follower has been called FRAMES times, or for 20 s."""
    deadline = time.monotonic() + 20.0
    while len(calls) < FRAMES and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()


EACH_FRAME_ONCE = 'each frame once, at its own time: none run twice, none skipped, none late'


def test_a_sim_time_timer_beside_its_clock_source_runs_once_at_each_frame(ros_init: Callable[..., None]) -> None:
    ros_init()
    follower, calls = sim_time_follower()
    source = ClockSource()
    executor = ros.spinning_executor([source, follower])  # the one-process robot's case: its own clock source
    executor.add_node(source)
    executor.add_node(follower)
    follow(executor, calls)
    assert calls == [FRAME_NS * (k + 1) for k in range(FRAMES)], EACH_FRAME_ONCE
    source.destroy_node()
    follower.destroy_node()


def test_a_sim_time_timer_follows_a_clock_source_in_another_process_once_at_each_frame(
        ros_init: Callable[..., None], dds_env: dict[str, str]) -> None:
    ros_init()
    follower, calls = sim_time_follower()
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 5)}  # ros_init's domain
    source = subprocess.Popen([sys.executable, __file__], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True)
    try:
        executor = ros.spinning_executor([follower])  # a controller of the three-process graph: /clock from sim_node
        executor.add_node(follower)
        follow(executor, calls)
    finally:
        source.send_signal(signal.SIGINT)
        _, errors = source.communicate(timeout=10)
    assert calls == [FRAME_NS * (k + 1) for k in range(FRAMES)], EACH_FRAME_ONCE
    assert source.returncode == 0, errors
    follower.destroy_node()


@pytest.mark.skipif(BACKEND != 'rclpy', reason='the choice between rclpy executors')
def test_under_rclpy_nodes_spin_on_the_events_executor_where_it_serves_them(
        ros_init: Callable[..., None]) -> None:
    import rclpy.executors
    import rclpy.node

    try:
        from rclpy.experimental import EventsExecutor  # noqa: F401 - a later Jazzy's backport
    except ImportError:
        expected = 'SingleThreadedExecutor'
    else:
        expected = 'EventsExecutor'
    ros_init()
    asker, answerer = Asker(), Answerer()
    assert type(ros.spinning_executor([asker, answerer])).__name__ == expected
    follower, _ = sim_time_follower()
    assert type(ros.spinning_executor([asker, follower])).__name__ == expected, \
        'a timer on sim time, its /clock from elsewhere: the seam\'s Node runs its due calls only'
    listener = Node('listener')
    listener.create_subscription(Int32, 'question', lambda msg, info: None, RELIABLE)
    assert type(ros.spinning_executor([listener])).__name__ == expected, \
        'a callback taking the message info: the seam\'s Node passes it under either executor'
    bare = rclpy.node.Node('bare', context=listener.context)
    bare.create_subscription(Int32, 'question', lambda msg, info: None, RELIABLE)
    assert isinstance(ros.spinning_executor([listener, bare]), rclpy.executors.SingleThreadedExecutor), \
        'rclpy\'s own Node, its callback as made: the executor that passes the info'
    bare.destroy_node()
    bare = rclpy.node.Node('bare', context=listener.context,
                           parameter_overrides=[Parameter('use_sim_time', value=True)])
    bare.create_timer(0.02, lambda: None)
    assert isinstance(ros.spinning_executor([bare]), rclpy.executors.SingleThreadedExecutor), \
        'rclpy\'s own Node, its sim-time timer as made: the executor that calls it when due only'
    bare.destroy_node()
    listener.destroy_node()
    follower.destroy_node()
    woken: list[int] = []
    guard = answerer.create_guard_condition(lambda: woken.append(1))  # type: ignore[attr-defined]
    executor = ros.spinning_executor([asker, answerer])
    assert isinstance(executor, rclpy.executors.SingleThreadedExecutor), 'the events executor takes no guards'
    executor.add_node(answerer)
    guard.trigger()
    asker.create_timer(0.01, lambda: request_stop() if len(asker.answers) >= 3 and woken else None)
    stopper = answerer.create_timer(20.0, request_stop)
    ros.spin(asker, executor)
    executor.shutdown()
    assert asker.answers[:3] == [1001, 1002, 1003]
    assert woken, 'the guard condition woke its callback'
    answerer.destroy_timer(stopper)
    answerer.destroy_node()
    asker.destroy_node()


if __name__ == '__main__':  # the clock source of the test above, as a process of its own
    sys.exit(run_node(ClockSource))
