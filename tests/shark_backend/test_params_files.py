"""Params files reach the nodes they name, by rclpy's matching rules, under either backend.

The packaged node parameter file keys its nodes ``/**/<node>``; a namespaced launch
(``namespace:=shark``) must still apply it, and a bare key must not leak into a
namespace, exactly as rclpy decides.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import yaml

from shark_backend import Node
from shark_sim.launcher import default_params_file


def _declared(name: str, *parameters: tuple[str, object]) -> dict[str, object]:
    node = Node(name)
    try:
        return {key: node.declare_parameter(key, default).value for key, default in parameters}
    finally:
        node.destroy_node()


def test_the_packaged_file_applies_in_a_namespace(ros_init: Callable[..., None]) -> None:
    packaged = yaml.safe_load(default_params_file().read_text(encoding='utf-8'))
    expected = packaged['/**/sim_node']['ros__parameters']['initial_depth']
    ros_init('--params-file', str(default_params_file()), '-r', '__ns:=/shark')
    assert _declared('sim_node', ('initial_depth', 2.0)) == {'initial_depth': expected}
    assert expected != 2.0, 'the file must differ from the default, or this proves nothing'


def test_keys_wildcards_and_precedence(ros_init: Callable[..., None], tmp_path: Path) -> None:
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({
        '/**': {'ros__parameters': {'everywhere': 1.0, 'level': 1.0}},
        'probe_a': {'ros__parameters': {'level': 2.0}},          # means /probe_a only
        '/*/probe_b': {'ros__parameters': {'level': 3.0}},       # one namespace token
        '/fleet/**': {'ros__parameters': {'fleet': True}},       # every node under /fleet
        '/other/**': {'ros__parameters': {'fleet': False, 'level': 9.0}},
    }, sort_keys=False), encoding='utf-8')
    ros_init('--params-file', str(path), '-r', '__ns:=/fleet', '-p', 'everywhere:=5.0')
    params = (('everywhere', 0.0), ('level', 0.0), ('fleet', False))
    assert _declared('probe_a', *params) == {'everywhere': 5.0, 'level': 1.0, 'fleet': True}
    assert _declared('probe_b', *params) == {'everywhere': 5.0, 'level': 3.0, 'fleet': True}


def test_a_node_prefixed_rule_reaches_that_node_only(ros_init: Callable[..., None], tmp_path: Path) -> None:
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({'probe_a': {'ros__parameters': {'level': 2.0}}}), encoding='utf-8')
    # rcl files a prefixed rule under its node's key: after the file's key of that name, so it wins.
    ros_init('--params-file', str(path), '-p', 'probe_a:level:=4.0', '-p', 'everywhere:=5.0',
             '-p', 'probe_b:only_b:=true')
    params = (('everywhere', 0.0), ('level', 0.0), ('only_b', False))
    assert _declared('probe_a', *params) == {'everywhere': 5.0, 'level': 4.0, 'only_b': False}
    assert _declared('probe_b', *params) == {'everywhere': 5.0, 'level': 0.0, 'only_b': True}
