"""The --ros-args command line, name resolution, parameters files and QoS mapping."""

from __future__ import annotations

from pathlib import Path

import pytest

from shark_backend.dds.arguments import (
    ArgumentError,
    ParameterRule,
    Remap,
    expand_name,
    parse_ros_arguments,
    resolve_topic,
)
from shark_backend.dds.parameters import (
    FloatingPointRange,
    IntegerRange,
    Parameter,
    ParameterDescriptor,
    ParameterException,
    check_range,
    node_key_matches,
    node_overrides,
    params_file_sections,
)
from shark_backend.dds.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, as_profile


def test_parses_what_users_type(tmp_path: Path) -> None:
    args = parse_ros_arguments(['prog', 'keep', '--ros-args', '-p', 'rate_hz:=500.0', '--param', 'real_time:=false',
                                '--params-file', str(tmp_path / 'p.yaml'), '-r', '__ns:=/fleet', '-r',
                                '__node:=sim2', '-r', 'odom:=truth', '-r', 'gait_node:cmd:=/x', '--log-level',
                                'debug', '--', 'after'])
    assert args.parameter_sources == [ParameterRule('rate_hz', 500.0), ParameterRule('real_time', False),
                                      tmp_path / 'p.yaml']
    assert (args.namespace, args.node_name, args.log_level) == ('/fleet', 'sim2', 'DEBUG')
    assert args.remaps == [Remap('odom', 'truth'), Remap('cmd', '/x', 'gait_node')]
    assert args.remaining == ['prog', 'keep', 'after']


def test_a_node_prefix_scopes_a_parameter_rule_as_rcl_reads_it() -> None:
    args = parse_ros_arguments(['prog', '--ros-args', '-p', 'sim_node:real_time:=false',
                                '-p', 'robot_parameters:=/a/base.yaml:/b/overlay.yaml', '-p', 'sim_node:a.b:=1'])
    assert args.parameter_sources == [ParameterRule('real_time', False, 'sim_node'),
                                      ParameterRule('robot_parameters', '/a/base.yaml:/b/overlay.yaml'),
                                      ParameterRule('a.b', 1, 'sim_node')]
    rules = args.parameter_sources
    assert node_overrides(rules, '/sim_node') == {'real_time': False, 'a.b': 1,
                                                  'robot_parameters': '/a/base.yaml:/b/overlay.yaml'}
    assert node_overrides(rules, '/gait_node') == {'robot_parameters': '/a/base.yaml:/b/overlay.yaml'}


@pytest.mark.parametrize(('argv', 'message'), [
    (['p', '--ros-args', '-p'], '-p: missing its value'),
    (['p', '--ros-args', '-p', 'rate'], r"-p 'rate': expected name:=value"),
    (['p', '--ros-args', '--bogus'], "unknown ROS argument '--bogus'"),
])
def test_bad_arguments_say_what_is_wrong(argv: list[str], message: str) -> None:
    with pytest.raises(ArgumentError, match=message):
        parse_ros_arguments(argv)


def test_name_resolution() -> None:
    assert expand_name('imu/data', '/shark', 'sim_node') == '/shark/imu/data'
    assert expand_name('/clock', '/shark', 'sim_node') == '/clock'
    assert expand_name('~/debug', '/shark', 'sim_node') == '/shark/sim_node/debug'
    assert expand_name('odom', '/', 'sim_node') == '/odom'
    assert resolve_topic('odom', '/s', 'sim_node', [Remap('odom', 'truth')]) == '/s/truth'
    assert resolve_topic('odom', '/s', 'sim_node', [Remap('odom', 'truth', 'other')]) == '/s/odom'
    with pytest.raises(ArgumentError, match='invalid topic name'):
        expand_name('bad name', '/', 'n')


def test_params_file_sections(tmp_path: Path) -> None:
    path = tmp_path / 'params.yaml'
    path.write_text('/**:\n  ros__parameters: {use_sim_time: true}\nsim_node:\n  ros__parameters:\n'
                    '    rate_hz: 500.0\n    nested: {depth: 3.0}\n/shark:\n  gait_node:\n'
                    '    ros__parameters: {rate_hz: 1.0}\n')
    assert params_file_sections(path) == {'/**': {'use_sim_time': True},
                                          'sim_node': {'rate_hz': 500.0, 'nested.depth': 3.0},
                                          '/shark/gait_node': {'rate_hz': 1.0}}


def test_a_params_file_that_is_not_node_sections_is_refused(tmp_path: Path) -> None:
    path = tmp_path / 'params.yaml'
    path.write_text('sim_node:\n  rate_hz: 500.0\n')
    with pytest.raises(ParameterException, match='sim_node/rate_hz is not a node section'):
        params_file_sections(path)


@pytest.mark.parametrize(('key', 'node', 'applies'), [
    ('/**', '/sim_node', True),
    ('/**', '/a/b/sim_node', True),
    ('sim_node', '/sim_node', True),           # a key without '/' gets one
    ('sim_node', '/shark/sim_node', False),    # and so stays in the root namespace
    ('/sim_node', '/shark/sim_node', False),
    ('/shark/sim_node', '/shark/sim_node', True),
    ('/**/sim_node', '/sim_node', True),       # /** is zero or more namespace tokens
    ('/**/sim_node', '/a/b/sim_node', True),
    ('/**/sim_node', '/shark/gait_node', False),
    ('/*/sim_node', '/shark/sim_node', True),  # /* is exactly one token
    ('/*/sim_node', '/sim_node', False),
    ('/*/sim_node', '/a/b/sim_node', False),
    ('/shark/*', '/shark/gait_node', True),
    ('/*', '/sim_node', True),
    ('/*', '/shark/sim_node', False),
    ('sim', '/sim_node', False),               # whole names only
])
def test_node_keys_match_as_rclpy_matches_them(key: str, node: str, applies: bool) -> None:
    assert node_key_matches(key, node) is applies


def test_overrides_merge_in_rcl_order(tmp_path: Path) -> None:
    first, second = tmp_path / 'first.yaml', tmp_path / 'second.yaml'
    first.write_text('/**:\n  ros__parameters: {a: 1, b: 1}\n/**/sim_node:\n  ros__parameters: {a: 2}\n'
                     'gait_node:\n  ros__parameters: {a: 9}\n')
    second.write_text('/**:\n  ros__parameters: {a: 3, c: 3}\n')
    # The second file's /** values update the /** key, which comes before /**/sim_node: its a=2 still wins.
    assert node_overrides([first, second], '/shark/sim_node') == {'a': 2, 'b': 1, 'c': 3}
    # -p rules go under /**, so a later -p replaces the files' /** values but not a more specific key's.
    assert node_overrides([first, ParameterRule('a', 5), ParameterRule('b', 7)], '/shark/sim_node') == {
        'a': 2, 'b': 7}
    assert node_overrides([ParameterRule('a', 5), second], '/gait_node') == {'a': 3, 'c': 3}
    assert node_overrides([first], '/shark/gait_node') == {'a': 1, 'b': 1}


def test_parameter_types_and_ranges() -> None:
    assert Parameter('a', value=1.0).type_ is Parameter.Type.DOUBLE
    assert Parameter('a', value=1).type_ is Parameter.Type.INTEGER
    assert Parameter('a', value=True).type_ is Parameter.Type.BOOL
    assert Parameter('a', value=[1.0, 2.0]).type_ is Parameter.Type.DOUBLE_ARRAY
    descriptor = ParameterDescriptor(floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.2)])
    assert check_range('frequency', 1.0, descriptor) is None
    assert check_range('frequency', 1.5, descriptor) == (
        'Parameter frequency out of range Min: 0.0, Max: 1.2, value: 1.5')
    assert check_range('frequency', float('nan'), descriptor) is not None
    assert check_range('frequency', 1.2 * (1 + 1e-7), descriptor) is None, "rclpy's tolerance at the ends"
    stepped = ParameterDescriptor(integer_range=[IntegerRange(from_value=0, to_value=10, step=5)])
    assert check_range('count', 10, stepped) is None
    assert check_range('count', 11, stepped) == 'Parameter count out of range. Min: 0, Max: 10, value: 11'
    assert check_range('count', 3, stepped) == ('The parameter value for count is not a valid step. '
                                                'Min: 0, max: 10, value: 3, step: 5')


def test_qos_profiles_map_to_dds() -> None:
    profile = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    qos = profile.dds_policies(b'typehash=x;')
    text = str(qos)
    assert 'BestEffort' in text
    assert 'TransientLocal' in text
    assert 'KeepLast' in text
    assert as_profile(7).depth == 7
    with pytest.raises(ValueError, match='depth: must be >= 1'):
        QoSProfile(depth=0)
