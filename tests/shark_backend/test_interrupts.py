"""How spin ends, under either backend: signals between callbacks, never inside one; request_stop."""

from __future__ import annotations

import os
import signal
from collections.abc import Callable

import pytest

from shark_backend import Node, request_stop, ros, run_nodes


def test_sigint_inside_a_callback_waits_for_it_to_finish(ros_init: Callable[..., None]) -> None:
    ros_init()
    node = Node('interrupted')
    steps: list[str] = []

    def callback() -> None:
        steps.append('started')
        os.kill(os.getpid(), signal.SIGINT)  # the handler runs at the next bytecode, inside this callback
        steps.extend('work' for _ in range(1000))
        steps.append('finished')

    node.create_timer(0.001, callback)
    with pytest.raises(KeyboardInterrupt):
        ros.spin(node)
    assert steps[0] == 'started'
    assert steps[-1] == 'finished'
    assert len(steps) == 1002
    assert ros.ok(), 'the context outlives the interrupt, so the node can be destroyed cleanly'
    node.destroy_node()


def test_sigint_outside_callbacks_interrupts_at_once(ros_init: Callable[..., None]) -> None:
    ros_init()
    node = Node('idle')
    done: list[int] = []

    def outside_any_callback() -> None:
        os.kill(os.getpid(), signal.SIGINT)
        done.extend(range(1000))

    with pytest.raises(KeyboardInterrupt):
        outside_any_callback()
    assert len(done) < 1000
    ros.spin_once(node, timeout_sec=0.01)  # nothing was left pending for the next spin
    node.destroy_node()


def test_request_stop_ends_spin_after_the_callback_with_the_context_valid(ros_init: Callable[..., None]) -> None:
    ros_init()
    node = Node('finishing')
    ticks: list[int] = []

    def tick() -> None:
        ticks.append(len(ticks))
        if len(ticks) == 3:
            request_stop()
            ticks.append(-1)  # the callback still runs to its end

    node.create_timer(0.001, tick)
    ros.spin(node)  # returns, no exception
    assert ticks == [0, 1, 2, -1]
    assert ros.ok()
    node.get_logger().info('still able to log while being destroyed')
    node.destroy_node()
    ros.try_shutdown()
    assert not ros.ok()


def test_sigint_while_a_node_is_built_waits_for_it_then_ends_cleanly(dds_env: dict[str, str]) -> None:
    steps: list[str] = []

    class Slow(Node):
        def __init__(self) -> None:
            super().__init__('slow_to_build')
            os.kill(os.getpid(), signal.SIGINT)  # as Ctrl-C while a kernel compiles in the constructor
            steps.extend('work' for _ in range(1000))
            steps.append('built')

        def destroy_node(self) -> None:
            steps.append(f'destroyed ok={ros.ok()}')
            super().destroy_node()

    assert run_nodes([Slow], ['test', '--ros-args']) == 0
    assert steps[-2:] == ['built', 'destroyed ok=True'], 'built to the end, then destroyed with the context valid'
    assert len(steps) == 1002
    assert not ros.ok()
