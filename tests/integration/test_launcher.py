"""shark-launch: the graph starts (as separate processes, or the robot's nodes as one) and Ctrl-C stops it cleanly."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(('flags', 'simulator'), [((), 'sim_node'), (('--one-process',), 'robot')])
def test_ctrl_c_stops_the_graph_cleanly(dds_env: dict[str, str], flags: tuple[str, ...], simulator: str) -> None:
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 3)}
    process = subprocess.Popen([sys.executable, '-m', 'shark_sim.launcher', *flags], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert process.stdout is not None
        seen: list[str] = []
        end = time.monotonic() + 60.0
        while not any(f'[{simulator}]' in line and 'simulating at' in line for line in seen):
            assert time.monotonic() < end, seen
            seen.append(process.stdout.readline())
        time.sleep(2.0)
        start = time.monotonic()
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=15)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, out
    assert time.monotonic() - start < 6.0
    assert 'non-zero exit codes' not in out
    for node in ('sim_node', 'gait_node', 'barycenter_node'):  # each destroyed, saying what it published
        assert any(f'[{node}]: published' in line for line in out.splitlines()), out
