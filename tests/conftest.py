"""Shared fixtures: the robot's parameter set and its kernel vector, DDS set-up; backend-specific collection."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from shark_backend import BACKEND
from shark_description.parameters import SharkParameters, load_parameters
from shark_sim.model.vehicle import pack

# Imports that reach past the seam into the DDS backend or pip's cyclonedds.
REACHES_INTO_DDS = re.compile(
    r'^\s*(from|import)\s+(cyclonedds|shark_backend\.(dds|_dds)\b|shark_backend import dds\b)', re.MULTILINE)

MAX_DOMAIN = 232  # the last domain id Cyclone DDS's default port mapping allows
DOMAIN_SPAN = 13  # the highest offset a test module adds to the run's base domain


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Under rclpy, leave out the DDS backend's own tests.

    They load pip's cyclonedds, whose bundled libddsc must never sit in an rclpy
    process beside rmw_cyclonedds' own; every other test runs unchanged.
    """
    if BACKEND == 'dds' or collection_path.suffix != '.py' or not collection_path.is_file():
        return None
    return True if REACHES_INTO_DDS.search(collection_path.read_text(encoding='utf-8')) else None


@pytest.fixture(scope='session')
def params() -> SharkParameters:
    return load_parameters()


@pytest.fixture(scope='session')
def prm(params: SharkParameters) -> np.ndarray:
    return pack(params)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20221214)


CYCLONE_LOOPBACK = """<CycloneDDS><Domain Id="any"><General>
  <Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast>
</General><Discovery>
  <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>
  <Peers><Peer address="127.0.0.1"/></Peers>
</Discovery></Domain></CycloneDDS>
"""


@pytest.fixture(scope='session')
def dds_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Environment for DDS processes: loopback unicast only, and a domain of this run's own."""
    import os

    config = tmp_path_factory.mktemp('dds') / 'cyclonedds.xml'
    config.write_text(CYCLONE_LOOPBACK, encoding='utf-8')
    # Parallel runs differ by pid, or by SHARK_TEST_DOMAIN where two runs on one machine must not meet at all.
    domain = int(os.environ.get('SHARK_TEST_DOMAIN', 100 + os.getpid() % 100))
    if not 0 <= domain <= MAX_DOMAIN - DOMAIN_SPAN:
        raise pytest.UsageError(f'SHARK_TEST_DOMAIN {domain}: a run takes domains up to {DOMAIN_SPAN} above its base, '
                                f'and DDS domains end at {MAX_DOMAIN}; give 0 to {MAX_DOMAIN - DOMAIN_SPAN}')
    env = {**os.environ, 'CYCLONEDDS_URI': config.as_uri(), 'ROS_DOMAIN_ID': str(domain),
           'PYTHONUNBUFFERED': '1'}
    os.environ.update({'CYCLONEDDS_URI': env['CYCLONEDDS_URI'], 'ROS_DOMAIN_ID': env['ROS_DOMAIN_ID']})
    return env


@pytest.fixture
def ros_init(dds_env: dict[str, str]) -> Iterator[Callable[..., None]]:
    """Start an in-process DDS context with these --ros-args, to construct nodes directly."""
    from shark_backend import ros

    def start(*ros_args: str) -> None:
        ros.init(args=['test', '--ros-args', *ros_args], domain_id=int(dds_env['ROS_DOMAIN_ID']) + 5)

    yield start
    ros.try_shutdown()
