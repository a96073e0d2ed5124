"""The simulator's status messages as CDR bytes: battery, failsafe, seabed, collisions.

BatteryState keeps one byte layout (four cells, empty strings), so it is a
:class:`shark_types.wire.Template` written in place once a second; the others are
rare (on a change, once at start) and are serialized whole.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shark_description.parameters import SharkParameters
from shark_sim.battery import BatteryReading
from shark_sim.failsafe import Monitor
from shark_types import typestore
from shark_types.wire import Template

_NS = 1_000_000_000
# sensor_msgs/BatteryState constants
STATUS_DISCHARGING = 2
HEALTH_GOOD = 1
TECHNOLOGY_LIPO = 3


class BatteryMessage:
    """sensor_msgs/BatteryState of the pack: voltage (V), current (A, negative discharging), charge (A h)."""

    def __init__(self, params: SharkParameters, capacity: float) -> None:
        cells = round(params.battery.cells)
        self._template = Template('sensor_msgs/msg/BatteryState', {
            'header.frame_id': 'base_link', 'temperature': math.nan, 'capacity': capacity / 3600.0,
            'design_capacity': params.battery.capacity / 3600.0, 'power_supply_status': STATUS_DISCHARGING,
            'power_supply_health': HEALTH_GOOD, 'power_supply_technology': TECHNOLOGY_LIPO, 'present': True,
            'cell_voltage': np.zeros(cells, dtype=np.float32),
            'cell_temperature': np.full(cells, math.nan, dtype=np.float32)})
        self._values = self._template.writer(['voltage', 'current', 'charge', 'percentage'])
        self._cells = self._template.writer(['cell_voltage'])
        self._count = cells

    def message(self, ns: int, reading: BatteryReading) -> bytes:
        """The gauge's reading taken at ``ns``."""
        self._template.stamp(ns)
        self._values([reading.voltage, -reading.current, reading.charge / 3600.0, reading.fraction])
        self._cells([reading.cell_voltage] * self._count)
        return self._template.payload()


def _stamped(typename: str, ns: int, **fields: Any) -> bytes:
    store = typestore()
    cls = store.types[typename]
    header = store.types['std_msgs/msg/Header'](
        stamp=store.types['builtin_interfaces/msg/Time'](sec=ns // _NS, nanosec=ns % _NS), frame_id='')
    return bytes(store.serialize_cdr(cls(header=header, **fields), typename))


def failsafe_message(ns: int, monitor: Monitor, reason: str) -> bytes:
    """shark_interfaces/FailsafeStatus of the monitor now."""
    return _stamped('shark_interfaces/msg/FailsafeStatus', ns, state=monitor.mode.value,
                    causes=int(monitor.causes), reason=reason)


def text_message(text: str) -> bytes:
    """std_msgs/String (the seabed's spec as JSON)."""
    store = typestore()
    return bytes(store.serialize_cdr(store.types['std_msgs/msg/String'](data=text), 'std_msgs/msg/String'))


def count_message(count: int) -> bytes:
    """std_msgs/UInt32 (the collisions so far)."""
    store = typestore()
    return bytes(store.serialize_cdr(store.types['std_msgs/msg/UInt32'](data=count), 'std_msgs/msg/UInt32'))
