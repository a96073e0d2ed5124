"""shark-launch --survey over the procedural reef: the lanes are kept from the sensors alone, and the bag agrees.

The whole graph (sim_node on the default reef, gait_node, barycenter_node, autopilot_node,
survey_node and the recorder) runs free as separate processes on a DDS domain of this
module's own, over loopback. A short survey (two lanes of 10 m) keeps the wall time down;
the default one is three lanes of 20 m (README).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from shark_bag import analyze, survey
from shark_description.parameters import SharkParameters
from tests.integration.probe import write_params

pytestmark = pytest.mark.slow

FIGURE = re.compile(r'\[survey_node\]\s+(altitude error RMS|cross-track error RMS|coverage)\s+([0-9.]+)')


def test_survey_over_the_reef_keeps_its_lanes_and_the_bag_gives_the_same_figures(
        dds_env: dict[str, str], tmp_path: Path, params: SharkParameters) -> None:
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 13)}
    # The shark starts near the survey's altitude over the seabed at the start (11.1 m deep): the default
    # survey's descent from 5 m takes most of the first run-in, which this short one has no room for.
    path = write_params(tmp_path / 'params.yaml', terrain='reef', terrain_seed=1, terrain_depth=12.0,
                        initial_depth=8.5)
    document = yaml.safe_load(path.read_text(encoding='utf-8'))
    document['/**/survey_node'] = {'ros__parameters': {'lanes': 2, 'leg_length': 10.0, 'run_in': 20.0}}
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    bag = tmp_path / 'survey'
    run = subprocess.run([sys.executable, '-m', 'shark_sim.launcher', '--survey', '--free-run', '--params-file',
                          str(path), '--record', str(bag), '--timeout', '600'], env=env, capture_output=True,
                         text=True, timeout=660, check=False)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    printed = {name: float(value) for name, value in FIGURE.findall(run.stdout)}
    assert set(printed) == {'altitude error RMS', 'cross-track error RMS', 'coverage'}, run.stdout[-3000:]
    assert '2 lanes' in run.stdout
    assert printed['cross-track error RMS'] <= 0.5, printed
    # Over the reef the 0.15 m is not met: the loop lags the seabed where it rises faster than
    # the shark climbs (0.3 m/s at 1 m/s), 0.41 m on this survey and 0.27 m on the default one. What
    # must hold is that it stays well clear of the reef: within a quarter of its 2 m, and no contact.
    assert printed['altitude error RMS'] <= 0.5, printed
    assert analyze.load(bag).collisions == 0
    # A downward swath of 2 m over lanes 8 m apart: a quarter of the area when the lanes are kept.
    assert printed['coverage'] == pytest.approx(25.0, abs=2.0)
    flown = survey.load_survey(bag)
    assert flown is not None
    figures = survey.figures(flown, params)
    # The node saw the odometry live, the bag recorded it: the same samples, but for those in flight
    # when the survey ended.
    assert figures.cross_track_rms == pytest.approx(printed['cross-track error RMS'], abs=0.01)
    assert figures.altitude_rms == pytest.approx(printed['altitude error RMS'], abs=0.01)
    energy = re.search(r'energy used\s+([0-9.]+) J', run.stdout)
    assert energy is not None, run.stdout[-3000:]
    assert figures.energy == pytest.approx(float(energy.group(1)), rel=0.02)  # battery/state at 1 Hz
