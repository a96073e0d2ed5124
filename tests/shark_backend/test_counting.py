"""Counted publishers: what a node says it published, said once."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from shark_backend import Node, message
from shark_backend.counting import PublishCounts


class Talker(PublishCounts, Node):
    def __init__(self) -> None:
        super().__init__('talker')
        self.chatter = self.create_counted_publisher(message('std_msgs/msg/String'), 'chatter', 10)
        self.other = self.create_counted_publisher(message('std_msgs/msg/Int32'), '/other', 10)


def test_counts_are_logged_once_on_destroy(ros_init: Callable[..., None], capfd: pytest.CaptureFixture[str]) -> None:
    ros_init()
    node = Talker()
    for i in range(3):
        node.chatter.publish(message('std_msgs/msg/String')(data=f'hello {i}'))
    node.other.publish(message('std_msgs/msg/Int32')(data=7))
    assert (node.chatter.count, node.other.count) == (3, 1)
    node.destroy_node()
    node.destroy_node()  # shutdown and main() may both destroy a node
    logged = capfd.readouterr().err
    assert logged.count('published: ') == 1
    assert 'published: /chatter 3, /other 1' in logged
