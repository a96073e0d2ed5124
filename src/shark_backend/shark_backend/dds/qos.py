"""rclpy-shaped QoS profiles and their Cyclone DDS policies (ros2-wire conventions)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum

from cyclonedds.qos import Policy, Qos
from cyclonedds.util import duration

from shark_backend.dds.clock import Duration


class HistoryPolicy(Enum):
    """Samples a reader or writer keeps."""

    KEEP_LAST = 'keep_last'
    KEEP_ALL = 'keep_all'


class ReliabilityPolicy(Enum):
    """Whether lost samples are resent."""

    RELIABLE = 'reliable'
    BEST_EFFORT = 'best_effort'


class DurabilityPolicy(Enum):
    """Whether late joiners get the last samples."""

    VOLATILE = 'volatile'
    TRANSIENT_LOCAL = 'transient_local'


@dataclass(frozen=True)
class QoSProfile:
    """A ROS 2 QoS profile, with rclpy's attribute names; a zero ``lifespan`` means infinite."""

    depth: int = 10
    history: HistoryPolicy = HistoryPolicy.KEEP_LAST
    reliability: ReliabilityPolicy = ReliabilityPolicy.RELIABLE
    durability: DurabilityPolicy = DurabilityPolicy.VOLATILE
    lifespan: Duration = field(default_factory=Duration)

    def __post_init__(self) -> None:
        if self.history is HistoryPolicy.KEEP_LAST and self.depth < 1:
            raise ValueError(f'depth: must be >= 1 for keep-last history, got {self.depth}')

    def dds_policies(self, user_data: bytes) -> Qos:
        """Cyclone policies for a reader or writer with this profile and USER_DATA."""
        policies = [
            Policy.History.KeepLast(self.depth) if self.history is HistoryPolicy.KEEP_LAST else Policy.History.KeepAll,
            Policy.Reliability.Reliable(duration(milliseconds=100))
            if self.reliability is ReliabilityPolicy.RELIABLE else Policy.Reliability.BestEffort,
            Policy.Durability.TransientLocal
            if self.durability is DurabilityPolicy.TRANSIENT_LOCAL else Policy.Durability.Volatile,
            Policy.Userdata(user_data),
            # Jazzy accepts XCDR1 only.
            Policy.DataRepresentation(use_cdrv0_representation=True),
        ]
        if self.lifespan.nanoseconds:
            policies.append(Policy.Lifespan(self.lifespan.nanoseconds))
        return Qos(*policies)



qos_profile_system_default = QoSProfile()
qos_profile_sensor_data = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
qos_profile_rosout_default = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                        lifespan=Duration(seconds=10.0))
qos_profile_clock = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
qos_profile_discovery_info = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
qos_profile_services_default = QoSProfile(depth=10)
# Deep queues, so that requests (and events) are not lost.
qos_profile_parameters = QoSProfile(depth=1000)
qos_profile_parameter_events = QoSProfile(depth=1000)


@dataclass(frozen=True, kw_only=True)
class SubscriptionEventCallbacks:
    """rclpy's container of a subscription's QoS event callbacks, as far as this backend has them.

    This backend raises no QoS events (rclpy's default callbacks warn of an incompatible QoS or
    type), so it takes no callbacks, and ``use_default_callbacks`` changes nothing here.
    """

    use_default_callbacks: bool = True


def as_profile(qos: QoSProfile | int) -> QoSProfile:
    """rclpy accepts a bare depth where a profile is expected."""
    if isinstance(qos, int):
        return replace(qos_profile_system_default, depth=qos)
    return qos
