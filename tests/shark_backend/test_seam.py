"""The seam holds the backend's API to rclpy's: every call the nodes make binds to both.

RCLPY_JAZZY transcribes the parameter lists of the rclpy functions the nodes use,
from rclpy's jazzy branch (rclpy/node.py, utilities.py, __init__.py, clock.py,
time.py, publisher.py at commit 85415f71; client.py and task.py for services; executors.py
for the executor):
positional names in order, the required ones, and keyword-only names.
"""

from __future__ import annotations

import ast
import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import shark_backend
from shark_backend._dds import ros
from shark_backend.dds.clock import Clock, Time
from shark_backend.dds.node import Node, Publisher, SingleThreadedExecutor, Subscription
from shark_backend.dds.services import Client, Future

SRC = Path(__file__).resolve().parents[2] / 'src'
NODE_SOURCES = [SRC / 'shark_sim' / 'shark_sim' / 'sim_node.py', SRC / 'shark_sim' / 'shark_sim' / 'mission.py',
                SRC / 'shark_control' / 'shark_control' / 'gait_node.py',
                SRC / 'shark_control' / 'shark_control' / 'barycenter_node.py',
                SRC / 'shark_backend' / 'shark_backend' / '__init__.py',  # run_node, the nodes' main()
                SRC / 'shark_backend' / 'shark_backend' / 'counting.py',  # the nodes' counted publishers
                SRC / 'shark_bag' / 'shark_bag' / 'recorder.py', SRC / 'shark_bag' / 'shark_bag' / 'play.py',
                SRC / 'shark_sim' / 'shark_sim' / 'robot.py']

# name: (positional parameters without self, how many of them are required, keyword-only parameters)
RCLPY_JAZZY: dict[str, tuple[list[str], int, list[str]]] = {
    'Node.__init__': (['node_name'], 1, ['context', 'cli_args', 'namespace', 'use_global_arguments', 'enable_rosout',
                                         'start_parameter_services', 'parameter_overrides',
                                         'allow_undeclared_parameters',
                                         'automatically_declare_parameters_from_overrides', 'enable_logger_service']),
    'Node.get_name': ([], 0, []),
    'Node.get_namespace': ([], 0, []),
    'Node.get_clock': ([], 0, []),
    'Node.get_logger': ([], 0, []),
    'Node.declare_parameter': (['name', 'value', 'descriptor', 'ignore_override'], 1, []),
    'Node.get_parameter': (['name'], 1, []),
    'Node.set_parameters': (['parameter_list'], 1, []),
    'Node.add_on_set_parameters_callback': (['callback'], 1, []),
    'Node.create_publisher': (['msg_type', 'topic', 'qos_profile'], 3,
                              ['callback_group', 'event_callbacks', 'qos_overriding_options', 'publisher_class']),
    'Node.create_subscription': (['msg_type', 'topic', 'callback', 'qos_profile'], 4,
                                 ['callback_group', 'event_callbacks', 'qos_overriding_options', 'raw']),
    'Node.create_timer': (['timer_period_sec', 'callback', 'callback_group', 'clock', 'autostart'], 2, []),
    'Node.destroy_node': ([], 0, []),
    'Node.destroy_publisher': (['publisher'], 1, []),
    'Node.create_service': (['srv_type', 'srv_name', 'callback'], 3, ['qos_profile', 'callback_group']),
    'Node.create_client': (['srv_type', 'srv_name'], 2, ['qos_profile', 'callback_group']),
    'Client.call_async': (['request'], 1, []),
    'Client.wait_for_service': (['timeout_sec'], 0, []),
    'Client.service_is_ready': ([], 0, []),
    'Future.done': ([], 0, []),
    'Future.result': ([], 0, []),
    'Future.add_done_callback': (['callback'], 1, []),
    'Publisher.publish': (['msg'], 1, []),
    'Publisher.get_subscription_count': ([], 0, []),
    'Subscription.get_publisher_count': ([], 0, []),
    'Clock.now': ([], 0, []),
    'Time.to_msg': ([], 0, []),
    'SingleThreadedExecutor.__init__': ([], 0, ['context']),
    'SingleThreadedExecutor.add_node': (['node'], 1, []),
    'SingleThreadedExecutor.remove_node': (['node'], 1, []),
    'SingleThreadedExecutor.get_nodes': ([], 0, []),
    'SingleThreadedExecutor.spin_once': (['timeout_sec'], 0, []),
    'SingleThreadedExecutor.spin': ([], 0, []),
    'SingleThreadedExecutor.shutdown': (['timeout_sec'], 0, []),
    'init': ([], 0, ['args', 'context', 'domain_id', 'signal_handler_options']),
    'spin': (['node', 'executor'], 1, []),
    'spin_once': (['node'], 1, ['executor', 'timeout_sec']),
    'spin_until_future_complete': (['node', 'future', 'executor', 'timeout_sec'], 2, []),
    'ok': ([], 0, ['context']),
    'shutdown': ([], 0, ['context', 'uninstall_handlers']),
    'try_shutdown': ([], 0, ['context']),
}

OURS: dict[str, Callable[..., Any]] = {
    **{f'Node.{n}': getattr(Node, n) for n in ('__init__', 'get_name', 'get_namespace', 'get_clock', 'get_logger',
                                               'declare_parameter', 'get_parameter', 'set_parameters',
                                               'add_on_set_parameters_callback', 'create_publisher',
                                               'create_subscription', 'create_timer', 'destroy_node',
                                               'destroy_publisher', 'create_service', 'create_client')},
    **{f'Client.{n}': getattr(Client, n) for n in ('call_async', 'wait_for_service', 'service_is_ready')},
    **{f'Future.{n}': getattr(Future, n) for n in ('done', 'result', 'add_done_callback')},
    'Publisher.publish': Publisher.publish, 'Publisher.get_subscription_count': Publisher.get_subscription_count,
    'Subscription.get_publisher_count': Subscription.get_publisher_count,
    'Clock.now': Clock.now, 'Time.to_msg': Time.to_msg,
    **{f'SingleThreadedExecutor.{n}': getattr(SingleThreadedExecutor, n)
       for n in ('__init__', 'add_node', 'remove_node', 'get_nodes', 'spin_once', 'spin', 'shutdown')},
    **{n: getattr(ros, n) for n in ('init', 'spin', 'spin_once', 'spin_until_future_complete', 'ok', 'shutdown',
                                    'try_shutdown')},
}


def reference_signature(name: str) -> inspect.Signature:
    positional, required, keywords = RCLPY_JAZZY[name]
    params = [inspect.Parameter(p, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                default=inspect.Parameter.empty if i < required else None)
              for i, p in enumerate(positional)]
    params += [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=None) for k in keywords]
    return inspect.Signature(params)


def our_signature(name: str) -> inspect.Signature:
    sig = inspect.signature(OURS[name])
    params = [p for p in sig.parameters.values() if p.name != 'self']
    return sig.replace(parameters=params)


def calls_in_nodes() -> list[tuple[str, int, list[str], str]]:
    """(API name, positional count, keyword names, where) of every seam call in the node sources."""
    methods = {name.split('.', 1)[1]: name for name in RCLPY_JAZZY if name.startswith('Node.')}
    found = []
    for path in NODE_SOURCES:
        for call in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            if not isinstance(call, ast.Call) or not isinstance(call.func, ast.Attribute):
                continue
            owner, attr = call.func.value, call.func.attr
            if isinstance(owner, ast.Name) and owner.id == 'self' and attr in methods:
                api = methods[attr]
            elif isinstance(owner, ast.Name) and owner.id == 'ros' and attr in RCLPY_JAZZY:
                api = attr
            elif isinstance(owner, ast.Call) and isinstance(owner.func, ast.Name) and owner.func.id == 'super' \
                    and attr == '__init__':
                api = 'Node.__init__'
            else:
                continue
            found.append((api, len(call.args), [k.arg for k in call.keywords if k.arg],
                          f'{path.name}:{call.lineno}'))
    return found


def test_the_nodes_use_the_seam() -> None:
    used = {api for api, *_ in calls_in_nodes()}
    assert {'Node.__init__', 'Node.declare_parameter', 'Node.create_publisher', 'Node.create_subscription',
            'Node.create_timer', 'init', 'spin', 'try_shutdown'} <= used


@pytest.mark.parametrize(('api', 'positional', 'keywords', 'where'), calls_in_nodes())
def test_every_call_binds_to_rclpy_and_to_ours(api: str, positional: int, keywords: list[str], where: str) -> None:
    arguments = [object()] * positional
    named = dict.fromkeys(keywords, object())
    reference_signature(api).bind(*arguments, **named)
    our_signature(api).bind(*arguments, **named)


@pytest.mark.parametrize('api', sorted(RCLPY_JAZZY))
def test_our_parameters_are_rclpys(api: str) -> None:
    positional, required, keywords = RCLPY_JAZZY[api]
    ours = list(our_signature(api).parameters.values())
    our_positional = [p.name for p in ours if p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD]
    assert our_positional == positional[:len(our_positional)], 'positional names in rclpy order'
    assert len(our_positional) >= required, 'every required rclpy parameter'
    for param in ours:
        if param.kind is inspect.Parameter.KEYWORD_ONLY:
            assert param.name in keywords or param.name in positional, f'{param.name} unknown to rclpy'
        if param.default is inspect.Parameter.empty:
            assert param.name in positional[:required], f'{param.name} required here, optional in rclpy'


def test_the_seam_exports_the_same_names_for_both_backends() -> None:
    from shark_backend import _dds

    rclpy_side = ast.parse((SRC / 'shark_backend' / 'shark_backend' / '_rclpy.py').read_text(encoding='utf-8'))
    exported = next(n for n in rclpy_side.body if isinstance(n, ast.Assign)
                    and any(isinstance(t, ast.Name) and t.id == '__all__' for t in n.targets))
    names = {e.value for e in exported.value.elts}  # type: ignore[attr-defined]
    assert names == set(_dds.__all__)
    assert set(shark_backend.__all__) - {'BACKEND', 'run_node', 'run_nodes', 'request_stop'} == names
    assert shark_backend.BACKEND == 'dds'


@pytest.mark.parametrize('api', ['init', 'spin', 'spin_once', 'spin_until_future_complete'])
def test_the_rclpy_side_wraps_rclpy_with_its_own_signature(api: str) -> None:
    """_rclpy.py replaces rclpy's signal handling in init/spin/spin_once; the wrappers keep rclpy's parameters."""
    rclpy_side = ast.parse((SRC / 'shark_backend' / 'shark_backend' / '_rclpy.py').read_text(encoding='utf-8'))
    function = next(n for n in rclpy_side.body if isinstance(n, ast.FunctionDef) and n.name == api)
    positional, required, keywords = RCLPY_JAZZY[api]
    assert [a.arg for a in function.args.args] == positional
    assert len(function.args.args) - len(function.args.defaults) == required
    assert [a.arg for a in function.args.kwonlyargs] == keywords
