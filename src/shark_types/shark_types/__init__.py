"""The project's ROS 2 type information, shared by both backends and the bag tools.

One home for what every process needs to know about message types, free of rclpy
and of cyclonedds, so that the offline bag tools and an rclpy process (beside
rmw_cyclonedds' own libddsc) never load pip's cyclonedds:

- :func:`typestore`: rosbags' Jazzy typestore with ``shark_interfaces/msg/*.msg``;
- :func:`type_hash`: the RIHS01 hash as rosidl computes it (``char`` as ``uint8``);
- :class:`TypeHash` and :func:`rihs01_text`: a hash as rclpy reports it, and the
  RIHS01 string of whatever a backend reports;
- :func:`ros2_msgdef`: the ``ros2msg`` text rosbag2 stores as an MCAP schema.
- :mod:`shark_types.wire`: messages as preallocated CDR bytes filled from numpy, which
  both backends publish as they are (the simulator's outputs, the controllers' setpoints).
"""

from __future__ import annotations

from shark_types.schema import ros2_msgdef
from shark_types.store import TypeHash, rihs01_text, type_hash, typestore

__all__ = ['TypeHash', 'rihs01_text', 'ros2_msgdef', 'type_hash', 'typestore']
