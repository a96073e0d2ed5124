"""The seam's names, from the Cyclone DDS backend."""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

from shark_backend.dds import node as _node
from shark_backend.dds.clock import Duration, Time
from shark_backend.dds.messages import message_class as message
from shark_backend.dds.node import ExternalShutdownException, Node, SingleThreadedExecutor
from shark_backend.dds.parameters import (
    FloatingPointRange,
    IntegerRange,
    InvalidParameterValueException,
    Parameter,
    ParameterDescriptor,
    SetParametersResult,
)
from shark_backend.dds.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    SubscriptionEventCallbacks,
    qos_profile_sensor_data,
    qos_profile_system_default,
)


def spinning_executor(nodes: Sequence[Node] = (), context: Any = None) -> SingleThreadedExecutor:
    """The executor that run_nodes runs ``nodes`` on: this backend has one."""
    return SingleThreadedExecutor(context=context)


def take_waiting(subscription: _node.Subscription, limit: int) -> list[tuple[Any, dict[str, int]]]:
    """What else waits on ``subscription``, taken now, at most ``limit``: (message, message info) pairs, each
    message as the subscription's callback gets it (CDR bytes where it is raw). This backend's executor
    hands a callback all that waited when it woke; what came since waits here."""
    return [(data if subscription.raw else subscription.deserialize(data), info)
            for data, info in subscription.take(limit)]


ros = SimpleNamespace(init=_node.init, ok=_node.ok, shutdown=_node.shutdown, try_shutdown=_node.try_shutdown,
                      spin=_node.spin, spin_once=_node.spin_once,
                      spin_until_future_complete=_node.spin_until_future_complete,
                      spinning_executor=spinning_executor, take_waiting=take_waiting,
                      remaining_args=_node.remaining_args)

__all__ = [
    'DurabilityPolicy', 'Duration', 'ExternalShutdownException', 'FloatingPointRange', 'HistoryPolicy',
    'IntegerRange', 'InvalidParameterValueException', 'Node', 'Parameter', 'ParameterDescriptor', 'QoSProfile',
    'ReliabilityPolicy', 'SetParametersResult', 'SingleThreadedExecutor', 'SubscriptionEventCallbacks', 'Time',
    'message', 'qos_profile_sensor_data',
    'qos_profile_system_default', 'ros',
]
