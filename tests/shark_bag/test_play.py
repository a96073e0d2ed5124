"""shark-bag-play onto a live subscriber: every message, in order, at the rate factor, with /clock."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from shark_backend import qos_profile_sensor_data
from shark_description.parameters import SharkParameters
from tests.integration.probe import Probe, stamp_s
from tests.shark_bag.test_analyze import write_turn

pytestmark = pytest.mark.slow


def test_plays_a_topic_subset_at_the_rate_with_clock(tmp_path: Path, params: SharkParameters,
                                                     dds_env: dict[str, str]) -> None:
    write_turn(tmp_path / 'turn', params, duration=20.0)
    domain = int(dds_env['ROS_DOMAIN_ID']) + 6
    probe = Probe(domain)
    player = None
    try:
        # Deep enough for the whole bag: a probe starved of CPU on a loaded machine must not drop from its
        # own history what the player did deliver.
        probe.watch('odom', 'nav_msgs/msg/Odometry', 1000)
        probe.watch('imu/data', 'sensor_msgs/msg/Imu', 100)
        probe.watch('/clock', 'rosgraph_msgs/msg/Clock', qos_profile_sensor_data)
        player = subprocess.Popen([sys.executable, '-m', 'shark_bag.play', str(tmp_path / 'turn'), '--rate', '5',
                                   '--topics', '/odom', '--clock'], env={**dds_env, 'ROS_DOMAIN_ID': str(domain)},
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        start = time.monotonic()
        probe.spin_until(lambda: player.poll() is not None, 60.0, 'the player to finish')
        probe.spin_for(0.5)
        out = player.communicate()[0]
    finally:
        probe.close()
        if player is not None and player.poll() is None:
            player.kill()
            player.wait()
    assert player.returncode == 0, out
    assert 'played 1000 messages' in out
    odom = probe.samples['odom']
    assert len(odom) == 1000, 'every recorded message of the chosen topic'
    stamps = [stamp_s(m) for _, m in odom]
    assert stamps == sorted(stamps)
    assert not probe.samples['imu/data'], 'topics outside the subset stay silent'
    # 20 s of bag at 5x: 4 s of playback.
    span = odom[-1][0] - odom[0][0]
    assert span == pytest.approx(20.0 / 5, rel=0.1)
    clock = [m.clock.sec + m.clock.nanosec * 1e-9 for _, m in probe.samples['/clock']]
    assert clock
    assert clock == sorted(clock)
    assert time.monotonic() - start < 20.0


def test_missing_bag_is_a_clear_error(tmp_path: Path, dds_env: dict[str, str]) -> None:
    done = subprocess.run([sys.executable, '-m', 'shark_bag.play', str(tmp_path / 'nope')], env=dds_env,
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2
    assert 'cannot read the bag' in done.stderr
