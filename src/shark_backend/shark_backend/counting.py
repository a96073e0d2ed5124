"""Publishers that count what they send, so a node can say what it published.

A recording is checked against these counts ("nothing lost"). The wrapper works
over either backend's publisher, as it only calls ``publish`` and reads
``topic_name``; :class:`PublishCounts` gives a node counted publishers and logs
their counts once, when the node is destroyed.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


class CountingPublisher:
    """A publisher that counts the messages it sends."""

    def __init__(self, publisher: Any) -> None:
        self._publisher = publisher
        self.topic_name: str = publisher.topic_name
        self.count = 0

    def publish(self, msg: Any) -> None:
        """Publish ``msg`` and count it."""
        self._publisher.publish(msg)
        self.count += 1


def published_counts(publishers: Iterable[CountingPublisher]) -> str:
    """``/topic count, ...`` of these publishers, the form the nodes log."""
    return ', '.join(f'{p.topic_name} {p.count}' for p in publishers)


class PublishCounts:
    """Mixin before a Node class: ``create_counted_publisher``, and ``published: ...`` logged on destroy."""

    _counted_publishers: list[CountingPublisher] | None = None

    def create_counted_publisher(self, msg_type: Any, topic: str, qos: Any) -> CountingPublisher:
        """create_publisher, counted."""
        counted = CountingPublisher(self.create_publisher(msg_type, topic, qos))  # type: ignore[attr-defined]
        if self._counted_publishers is None:
            self._counted_publishers = []
        self._counted_publishers.append(counted)
        return counted

    def destroy_node(self) -> Any:
        """Log what was published (once: shutdown and main() may both destroy the node), then destroy."""
        counted, self._counted_publishers = self._counted_publishers, None
        if counted:
            self.get_logger().info(f'published: {published_counts(counted)}')  # type: ignore[attr-defined]
        return super().destroy_node()  # type: ignore[misc]
