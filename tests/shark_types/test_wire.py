"""Preallocated CDR messages: the writers store each number where rosbags' serialize_cdr puts it."""

from __future__ import annotations

import numpy as np
import pytest

from shark_types import typestore
from shark_types.wire import Template

STORE = typestore()


def test_writers_store_each_type_where_the_message_has_it() -> None:
    template = Template('sensor_msgs/msg/BatteryState',
                        {'header.frame_id': 'battery', 'cell_voltage': np.zeros(3, np.float32)})
    floats = template.writer(['voltage', 'current', 'cell_voltage'])
    status = template.writer(['power_supply_status', 'power_supply_technology'])
    floats(np.array([16.8, -2.5, 4.1, 4.2, 4.3]))  # doubles in, float32 fields: numpy's rounding
    status([2, 3])
    message = STORE.deserialize_cdr(template.payload(), 'sensor_msgs/msg/BatteryState')
    assert message.voltage == np.float32(16.8)
    assert message.current == np.float32(-2.5)
    assert message.cell_voltage.tolist() == np.array([4.1, 4.2, 4.3], dtype=np.float32).tolist()
    assert (message.power_supply_status, message.power_supply_technology) == (2, 3)
    assert message.header.frame_id == 'battery', 'the fields not written stay'
    assert message.percentage == 0.0, 'the fields not written stay'
    with pytest.raises(ValueError, match='5 values expected, got 4'):
        floats(np.zeros(4))
