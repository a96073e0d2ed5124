"""The parameter loader: SI conversion, and errors that name the key."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from shark_description.errors import ParameterError
from shark_description.parameters import (
    FormulationName,
    SharkParameters,
    default_parameter_file,
    load_parameters,
    parameters_from_dict,
    sources,
)


@pytest.fixture(scope='module')
def raw() -> dict[str, Any]:
    with default_parameter_file().open(encoding='utf-8') as stream:
        data: dict[str, Any] = yaml.safe_load(stream)
    return data


def edited(raw: dict[str, Any], group: str, key: str, **changes: object) -> dict[str, Any]:
    data = copy.deepcopy(raw)
    data[group][key].update(changes)
    return data


def test_loads_the_paper_figures_in_si(params: SharkParameters) -> None:
    assert params.rigid_body.mass == 8.2
    assert params.added_mass.X_udot == -1.68
    assert params.damping.N_r == -10.53
    assert params.gait.amplitudes == pytest.approx(tuple(math.radians(a) for a in (8.5, 23.17, 29.27)))
    assert params.gait.max_offset == pytest.approx(math.radians(12))
    assert params.depth_sensor.resolution == pytest.approx(20.0)  # 0.2 mbar in Pa
    assert params.imu.mag_range == pytest.approx(1.3e-3)  # 1300 uT in T


def test_every_entry_states_its_source() -> None:
    found = sources()
    assert len(found) > 100
    assert all(text.strip() for text in found.values())
    assert found['tail.link_length'].startswith('calibrated')


def test_missing_key_is_named(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    del data['damping']['Z_ww']
    with pytest.raises(ParameterError, match=r'^damping\.Z_ww: missing') as info:
        parameters_from_dict(data)
    assert info.value.key == 'damping.Z_ww'


def test_missing_group_is_named(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    del data['altimeter']
    with pytest.raises(ParameterError, match=r'^altimeter: missing'):
        parameters_from_dict(data)


def test_unknown_key_is_named(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data['tail']['fin_colour'] = {'value': 1, 'unit': '1', 'source': 'x'}
    with pytest.raises(ParameterError, match=r"^tail: unknown keys \['fin_colour'\]"):
        parameters_from_dict(data)


def test_wrong_dimension_unit_is_named(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r"^rigid_body\.length: unit 'deg' is a angle, expected 'm'"):
        parameters_from_dict(edited(raw, 'rigid_body', 'length', unit='deg'))


def test_unknown_unit_lists_the_accepted_ones(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r"^rigid_body\.mass: unknown unit 'lb', expected one of \['kg', 'g'\]"):
        parameters_from_dict(edited(raw, 'rigid_body', 'mass', unit='lb'))


def test_units_convert(raw: dict[str, Any]) -> None:
    params = parameters_from_dict(edited(raw, 'rigid_body', 'mass', value=8200, unit='g'))
    assert params.rigid_body.mass == pytest.approx(8.2)


def test_out_of_range_names_key_and_limits(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r'^added_mass\.X_udot: value 1\.68 kg = 1\.68 kg outside \[-100, 0\] kg'):
        parameters_from_dict(edited(raw, 'added_mass', 'X_udot', value=1.68))


def test_angle_limit_in_si_after_conversion(raw: dict[str, Any]) -> None:
    # 100 deg of offset is beyond the 45 deg sanity bound, even though 100 < 180.
    with pytest.raises(ParameterError, match=r'^gait\.max_offset: value 100 deg'):
        parameters_from_dict(edited(raw, 'gait', 'max_offset', value=100))


@pytest.mark.parametrize('bad', ['8.2', True, None, float('nan')])
def test_non_numbers_are_rejected(raw: dict[str, Any], bad: object) -> None:
    with pytest.raises(ParameterError, match=r'^rigid_body\.mass: '):
        parameters_from_dict(edited(raw, 'rigid_body', 'mass', value=bad))


def test_list_length_is_checked(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r'^gait\.phases: expected a list of 3 values'):
        parameters_from_dict(edited(raw, 'gait', 'phases', value=[0.0, -0.8]))


def test_empty_source_is_rejected(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r'^environment\.rho: empty source'):
        parameters_from_dict(edited(raw, 'environment', 'rho', source='  '))


def test_servo_must_cover_the_gait(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r'^joint_servo\.angle_limit: .* below the gait peak'):
        parameters_from_dict(edited(raw, 'joint_servo', 'angle_limit', value=40.0))


def test_home_within_travel(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r'^barycenter\.home_position: '):
        parameters_from_dict(edited(raw, 'barycenter', 'home_position', value=-0.05))


def test_fins_must_fit_the_width(raw: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match=r'^pectoral_fins\.span: '):
        parameters_from_dict(edited(raw, 'pectoral_fins', 'span', value=0.3))


def test_invalid_yaml_is_a_parameter_error(tmp_path: Path) -> None:
    bad = tmp_path / 'bad.yaml'
    bad.write_text('rigid_body: {mass: [\n', encoding='utf-8')
    with pytest.raises(ParameterError, match='not valid YAML'):
        load_parameters(bad)


def test_environment_override(tmp_path: Path, raw: dict[str, Any], monkeypatch: pytest.MonkeyPatch) -> None:
    other = tmp_path / 'other.yaml'
    other.write_text(yaml.safe_dump(edited(raw, 'restoring', 'BG', value=0.03)), encoding='utf-8')
    monkeypatch.setenv('SHARK_PARAMETERS', str(other))
    assert pytest.approx(0.03) == load_parameters().restoring.BG


def test_parameter_sets_are_frozen(params: SharkParameters) -> None:
    with pytest.raises(AttributeError):
        params.rigid_body.mass = 1.0  # type: ignore[misc]


def test_formulations_are_switches_with_their_own_calibration(params: SharkParameters) -> None:
    paper, emulator = params.formulations.paper, params.formulations.emulator
    for switch in ('fin_local_flow', 'fin_rest_drag_in_hull', 'stabilizer', 'free_surface', 'six_dof'):
        assert not getattr(paper, switch), switch
        assert getattr(emulator, switch), switch
    assert params.link_length(FormulationName.EMULATOR) == params.tail.link_length
    assert params.link_length(FormulationName.PAPER) == params.formulations.paper_link_length
    assert params.formulations.paper_link_length > 2 * params.tail.link_length, 'the fins drag the paper harder'
    assert params.formulations.get(FormulationName.PAPER) is paper
    assert sources()['formulations.paper_link_length'].startswith('calibrated')


@pytest.mark.parametrize('bad', [1, 'yes', None, 0.0])
def test_a_switch_takes_only_true_or_false(raw: dict[str, Any], bad: object) -> None:
    data = copy.deepcopy(raw)
    data['formulations']['paper']['stabilizer']['value'] = bad
    with pytest.raises(ParameterError, match=r'^formulations\.paper\.stabilizer: expected true or false'):
        parameters_from_dict(data)


def test_a_switch_states_its_source(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    del data['formulations']['emulator']['free_surface']['source']
    with pytest.raises(ParameterError, match=r'^formulations\.emulator\.free_surface: expected a mapping'):
        parameters_from_dict(data)

def _overlay(path: Path, body: dict[str, Any], provenance: bool = True) -> Path:
    document = {'provenance': {'tool': 'test', 'bags': ['b1']}, **body} if provenance else body
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


def test_an_overlay_replaces_its_entries_and_keeps_the_rest(tmp_path: Path, params: SharkParameters) -> None:
    from shark_description.parameters import load_parameter_files

    overlay = _overlay(tmp_path / 'fit.yaml', {'damping': {'N_r': {'value': -12.5, 'unit': 'kg m^2/s',
                                                                    'source': 'identified'}},
                                               'tail': {'link_length': {'value': 15.0, 'unit': 'cm',
                                                                        'source': 'identified'}}})
    merged = load_parameter_files([default_parameter_file(), overlay])
    assert merged.damping.N_r == -12.5
    assert merged.tail.link_length == pytest.approx(0.15)  # converted to SI as any entry is
    assert merged.damping.Y_v == params.damping.Y_v
    assert merged.rigid_body == params.rigid_body
    assert load_parameter_files([overlay]) == merged  # an overlay alone goes over the packaged set


def test_later_overlays_win(tmp_path: Path) -> None:
    from shark_description.parameters import load_parameter_files

    entry = {'unit': 'kg m^2/s', 'source': 'identified'}
    first = _overlay(tmp_path / 'a.yaml', {'damping': {'N_r': {'value': -12.0, **entry}}})
    second = _overlay(tmp_path / 'b.yaml', {'damping': {'N_r': {'value': -9.0, **entry}}})
    assert load_parameter_files([first, second]).damping.N_r == -9.0


def test_an_unknown_key_in_an_overlay_is_named(tmp_path: Path) -> None:
    from shark_description.parameters import load_parameter_files

    overlay = _overlay(tmp_path / 'typo.yaml', {'damping': {'N_rrr': {'value': -1.0, 'unit': 'kg m^2/rad',
                                                                       'source': 'identified'}}})
    with pytest.raises(ParameterError, match=r'^damping\.N_rrr: unknown key in .*typo\.yaml') as info:
        load_parameter_files([overlay])
    assert info.value.key == 'damping.N_rrr'
    bad_group = _overlay(tmp_path / 'group.yaml', {'dampening': {'N_r': {'value': -1.0}}})
    with pytest.raises(ParameterError, match=r'^dampening: unknown key'):
        load_parameter_files([bad_group])


def test_the_merged_set_is_validated_as_the_base_is(tmp_path: Path) -> None:
    from shark_description.parameters import load_parameter_files

    positive = _overlay(tmp_path / 'sign.yaml', {'damping': {'N_r': {'value': 3.0, 'unit': 'kg m^2/s',
                                                                      'source': 'identified'}}})
    with pytest.raises(ParameterError, match=r'^damping\.N_r: value 3\.0 .* outside \[-100, 0\]'):
        load_parameter_files([positive])
    no_source = _overlay(tmp_path / 'nosource.yaml', {'damping': {'N_r': {'value': -3.0, 'unit': 'kg m^2/s'}}})
    with pytest.raises(ParameterError, match=r"^damping\.N_r: missing 'source'"):
        load_parameter_files([no_source])
    # Across groups too: a drag fit that goes negative inside the fit's range.
    drag = _overlay(tmp_path / 'drag.yaml', {'pectoral_fins': {'drag_quadratic': {
        'value': -1.0, 'unit': '1/rad^2', 'source': 'identified'}}})
    with pytest.raises(ParameterError, match=r'^pectoral_fins\.drag_quadratic: the drag fit'):
        load_parameter_files([drag])


def test_a_node_parameter_lists_its_files_by_os_pathsep(tmp_path: Path) -> None:
    from shark_description.parameters import load_parameter_string, split_parameter_paths

    assert split_parameter_paths('') == []
    assert split_parameter_paths('/a/base.yaml:/b/fit.yaml:') == ['/a/base.yaml', '/b/fit.yaml']
    overlay = _overlay(tmp_path / 'fit.yaml', {'damping': {'N_r': {'value': -11.0, 'unit': 'kg m^2/s',
                                                                    'source': 'identified'}}})
    assert load_parameter_string(f'{default_parameter_file()}:{overlay}').damping.N_r == -11.0
