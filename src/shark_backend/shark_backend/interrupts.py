"""How a node's process ends, the same under both backends: Ctrl-C, SIGTERM, or a node's own stop.

rclpy's own handlers shut the context down the instant SIGINT arrives, while a
callback may still be running: its next publish raises "publisher's context is
invalid" (exit 1), and whatever the node logs while it is destroyed fails to
reach /rosout. Here a signal never cuts a callback short: it is held until the
callbacks of this spin are done and then surfaces from spin() as
KeyboardInterrupt, with the context still valid, so ``run_node`` destroys the
node first and shuts the context down last. A node that is done (a mission at its
end, a simulator at its duration) calls :func:`request_stop` instead of shutting
the context down from inside a callback, for the same reason.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable


class InterruptGate:
    """SIGINT/SIGTERM as KeyboardInterrupt, held while callbacks run; and stop requests."""

    def __init__(self) -> None:
        self.in_callbacks = False
        self.pending = False
        self.stop_requested = False

    def install(self) -> None:
        """Take SIGINT and SIGTERM (also where a shell started us with SIGINT ignored, as rclpy does)."""
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, self.on_signal)
            signal.signal(signal.SIGTERM, self.on_signal)

    def on_signal(self, signum: int, frame: object) -> None:
        if self.in_callbacks:
            self.pending = True
            return
        raise KeyboardInterrupt

    def callbacks(self) -> InterruptGate:
        """Run one spin's wait and callbacks; an interrupt that arrived meanwhile is raised after them.

        The gate is its own context manager: a generator's (contextlib) cost a spin about 2 us,
        a sixth of an idle spin's.
        """
        return self

    def __enter__(self) -> None:
        self.in_callbacks = True

    def __exit__(self, *exc_info: object) -> None:
        self.in_callbacks = False
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt

    def spin(self, spin_once: Callable[[], None]) -> None:
        """Call ``spin_once`` (one bounded wait and its callbacks) until interrupted or asked to stop."""
        self.stop_requested = False
        while not self.stop_requested:
            with self.callbacks():
                spin_once()
        self.stop_requested = False


GATE = InterruptGate()


def request_stop() -> None:
    """End the running spin() once the callbacks now running are done; the context stays valid.

    ``run_node`` then destroys the node (which logs what it published) and shuts the
    context down, in that order. Calling ``try_shutdown`` from a callback instead
    invalidates the context under the node's remaining work.
    """
    GATE.stop_requested = True
