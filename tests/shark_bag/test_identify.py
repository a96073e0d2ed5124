"""shark-identify: recovery of perturbed coefficients from emulator bags, identifiability, the overlay round trip.

The bags come from shark_bag.emulate (the batch's driven replay of the excitation
mission with the sensor models' noise, written as the graph records it), so the
truth is known: five coefficients off by 20 to 30 %.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from shark_bag import emulate, identify
from shark_bag.analyze import analyze
from shark_description.parameters import SharkParameters, load_parameter_files
from shark_sim import excitation

pytestmark = pytest.mark.slow

# Bags and replays both step at 2 ms (ten steps a servo frame): half the 1 ms of the simulator node, for
# the suite's time; the replay is exact at any step as long as the bag was made with the same one.
DT = 2e-3

# Each of five coefficients off by up to 30 %: thrust, surge drag, yaw damping, fin lift, pitch damping.
FACTORS = {'tail.link_length': 1.2, 'damping.X_uu': 0.75, 'damping.N_r': 1.3,
           'pectoral_fins.lift_slope': 0.8, 'damping.M_q': 1.25}


def truth_of(params: SharkParameters) -> tuple[SharkParameters, dict[str, float]]:
    coefficients = [identify.coefficient(name) for name in FACTORS]
    values = np.array([getattr(getattr(params, c.group), c.field) * FACTORS[c.name] for c in coefficients])
    return identify.with_values(params, coefficients, values), dict(zip(FACTORS, values, strict=True))


@pytest.fixture(scope='module')
def perturbed(tmp_path_factory: pytest.TempPathFactory, params: SharkParameters) -> tuple[Path, dict[str, float]]:
    truth, values = truth_of(params)
    folder = tmp_path_factory.mktemp('identify') / 'excite'
    bag = emulate.write_bag(folder, truth, excitation.EXCITATION, seed=1, dt=DT)
    return bag, values


@pytest.fixture(scope='module')
def ground_truth_overlay(perturbed: tuple[Path, dict[str, float]]) -> Path:
    bag, _ = perturbed
    out = bag.parent / 'overlay.yaml'
    assert identify.main([str(bag), '--fit', *FACTORS, '--out', str(out), '--dt', str(DT)]) == 0
    return out


def _assert_recovered(estimates: dict[str, dict[str, object]], truth: dict[str, float]) -> None:
    for name, value in truth.items():
        estimate = estimates[name]
        low, high = estimate['ci95']  # type: ignore[misc]
        assert low <= value <= high, f'{name}: truth {value:g} outside the 95 % interval [{low:g}, {high:g}]'
        # Not a vacuous interval: the fit must pin each coefficient far closer than the 20-30 % it started off.
        assert high - low < 0.05 * abs(value), f'{name}: interval [{low:g}, {high:g}] too wide to mean anything'
        assert estimate['identifiable'], name


def test_recovers_five_coefficients_from_ground_truth(ground_truth_overlay: Path,
                                                      perturbed: tuple[Path, dict[str, float]]) -> None:
    _, truth = perturbed
    report = json.loads(ground_truth_overlay.with_suffix('.json').read_text(encoding='utf-8'))
    _assert_recovered(report['estimates'], truth)
    assert report['fit']['converged']
    assert report['warnings'] == []
    assert ground_truth_overlay.with_suffix('.png').stat().st_size > 10_000
    correlation = np.array(report['correlation']['matrix'])
    assert correlation.shape == (5, 5)
    assert np.allclose(np.diag(correlation), 1.0)


def test_recovers_five_coefficients_from_the_sensors_alone(params: SharkParameters,
                                                           perturbed: tuple[Path, dict[str, float]]) -> None:
    bag, truth = perturbed
    _, result = identify.identify([bag], list(FACTORS), params, from_sensors=True, dt=DT)
    _assert_recovered({e.name: {'ci95': [e.low, e.high], 'identifiable': e.identifiable} for e in result.estimates},
                      truth)
    # The residuals are the sensors' noise: the model explains everything else.
    assert 0.9 < result.chi2_reduced < 1.1


def test_a_straight_cruise_flags_the_yaw_coefficients(tmp_path: Path, params: SharkParameters) -> None:
    factors = {name: FACTORS[name] for name in ('tail.link_length', 'damping.X_uu', 'damping.N_r')}
    coefficients = [identify.coefficient(name) for name in factors]
    truth = identify.with_values(params, coefficients, np.array(
        [getattr(getattr(params, c.group), c.field) * factors[c.name] for c in coefficients]))
    bag = emulate.write_bag(tmp_path / 'cruise', truth, (excitation.Leg('cruise', 25.0, 1.0),), seed=2, dt=DT)
    _, result = identify.identify([bag], [*factors, 'damping.N_rr'], params, from_sensors=True, dt=DT)
    verdict = {e.name: e.identifiable for e in result.estimates}
    # Surge is seen (the run starts from rest); a straight run never turns, so the yaw damping's linear
    # and quadratic parts, seen only through the tail's ripple, cannot be told apart.
    assert verdict == {'tail.link_length': True, 'damping.X_uu': True, 'damping.N_r': False, 'damping.N_rr': False}
    warnings = result.warnings()
    assert [w.split(' ')[0] for w in warnings] == ['damping.N_r', 'damping.N_rr']
    assert all('offset doublets' in w for w in warnings)


def _metrics(bag: Path, params: SharkParameters) -> list[dict[str, float]]:
    keys = ('mean_speed_m_s', 'yaw_rate_deg_s', 'diving_velocity_m_s')
    return [{k: s['ground_truth'][k] for k in keys} for s in analyze(bag, params, 3.0)['segments']
            if 'ground_truth' in s and 'mean_speed_m_s' in s['ground_truth']]


def test_the_overlay_reproduces_the_perturbed_bag(ground_truth_overlay: Path, params: SharkParameters,
                                                  perturbed: tuple[Path, dict[str, float]]) -> None:
    bag, _ = perturbed
    document = yaml.safe_load(ground_truth_overlay.read_text(encoding='utf-8'))
    assert document['provenance']['bags'] == [str(bag)]
    assert set(document) == {'provenance', 'tail', 'damping', 'pectoral_fins'}
    fitted = load_parameter_files([ground_truth_overlay])  # an overlay alone goes over the packaged set
    assert fitted.damping.N_r == pytest.approx(params.damping.N_r * FACTORS['damping.N_r'], rel=1e-3)
    assert fitted.damping.Y_v == params.damping.Y_v
    replay = emulate.write_bag(bag.parent / 'with_overlay', fitted, excitation.EXCITATION, seed=7, dt=DT)
    measured, reproduced = _metrics(bag, params), _metrics(replay, params)
    assert len(measured) == len(reproduced) >= 8
    for got, want in zip(reproduced, measured, strict=True):
        for key, value in want.items():
            # Within 2 %; near zero (straight legs' yaw rates, level legs' dives) within 2 % of the scale.
            scale = {'mean_speed_m_s': 1.0, 'yaw_rate_deg_s': 6.0, 'diving_velocity_m_s': 0.15}[key]
            assert math.isclose(got[key], value, rel_tol=0.02, abs_tol=0.02 * scale), (key, got[key], value)
