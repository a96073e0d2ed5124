"""shark-sweep end to end: one recorded, analyzed bag per case, agreeing with the batch model."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def test_sweep_records_analyzes_and_compares(tmp_path: Path, dds_env: dict[str, str]) -> None:
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 7)}
    # A diving turn: every metric the sweep compares is well away from zero.
    done = subprocess.run([sys.executable, '-m', 'shark_bag.sweep', '--frequencies', '0.8', '1.2', '--offsets', '8',
                           '--fins', '20', '--out', str(tmp_path)], env=env, capture_output=True, text=True,
                          timeout=400, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    result = json.loads((tmp_path / 'sweep.json').read_text())
    assert result['swept'] == 'frequency_hz'
    assert [c['frequency_hz'] for c in result['cases']] == [0.8, 1.2]
    assert len(list((tmp_path / 'bags').iterdir())) == 2
    assert (tmp_path / 'sweep.png').read_bytes()[:4] == b'\x89PNG'
    speeds = [c['graph']['mean_speed_m_s'] for c in result['cases']]
    assert speeds[1] > speeds[0], 'faster beats swim faster through the graph too'
    for case in result['cases']:
        assert case['batch']['mean_speed_m_s'] > 0.3
        assert case['batch']['yaw_rate_deg_s'] > 1.0
        assert case['batch']['diving_velocity_m_s'] > 0.05
        for metric, difference in case['relative_difference'].items():
            assert difference == pytest.approx(
                (case['graph'][metric] - case['batch'][metric]) / case['batch'][metric])
            assert abs(difference) < 0.02, f'{metric} at {case["frequency_hz"]} Hz: graph vs batch {difference:+.2%}'
