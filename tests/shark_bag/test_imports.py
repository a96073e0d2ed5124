"""The bag tools load no cyclonedds: pip's copy bundles its own libddsc, which must never sit in an rclpy
process beside rmw_cyclonedds' one, and the offline tools need no DDS at all.

Each check imports the modules in a fresh interpreter with SHARK_BACKEND unset, where an import finder
refuses cyclonedds. The offline tools must import without it (and without rclpy); the tools that join a
graph must reach ROS only through the seam ``shark_backend``, so with a stand-in rclpy (every name a
placeholder class, enough to import) they load the seam's rclpy side and never ``shark_backend.dds``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BAG_MODULES = {p.stem for p in (ROOT / 'src' / 'shark_bag' / 'shark_bag').glob('*.py')}
OFFLINE = ['__init__', 'analyze', 'bag', 'columns', 'emulate', 'errors', 'identify', 'repair']
ON_THE_GRAPH = ['play', 'recorder', 'sweep']

FINDERS = """
import importlib.abc, importlib.util, json, sys

class Refuse(importlib.abc.MetaPathFinder):
    def __init__(self, names):
        self.names = names
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in self.names:
            raise ImportError(f'{name} is refused by the test')
        return None

class _AnyAttribute(type):
    def __getattr__(cls, attr):
        return cls

class Placeholder(metaclass=_AnyAttribute):  # any name, attribute or call: enough for module-level QoS constants
    def __init__(self, *args, **kwargs):
        pass
    def __getattr__(self, attr):
        return Placeholder

class StandIn(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def __init__(self, names):
        self.names = names
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in self.names:
            return importlib.util.spec_from_loader(name, self, is_package=True)
        return None
    def create_module(self, spec):
        return None
    def exec_module(self, module):
        module.__getattr__ = lambda attr: type(attr, (Placeholder,), {})
"""


def import_in_subprocess(modules: list[str], refused: list[str], stand_ins: list[str]) -> dict[str, object]:
    code = FINDERS + f"""
sys.meta_path[:0] = [Refuse({refused!r}), StandIn({stand_ins!r})]
for module in {modules!r}:
    importlib.import_module(module)
seam = sys.modules.get('shark_backend')
print(json.dumps({{'loaded': sorted(m for m in sys.modules if m.split('.')[0] == 'cyclonedds'
                                    or m.startswith('shark_backend.dds')),
                  'backend': getattr(seam, 'BACKEND', None)}}))
"""
    env = {k: v for k, v in os.environ.items() if k != 'SHARK_BACKEND'}
    done = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True, timeout=120,
                          check=False, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    result: dict[str, object] = json.loads(done.stdout.splitlines()[-1])
    return result


def test_every_module_is_checked() -> None:
    assert set(OFFLINE) | set(ON_THE_GRAPH) == BAG_MODULES


def test_the_refusal_bites() -> None:
    # Without the stand-in rclpy the seam falls back to the DDS backend, which needs cyclonedds.
    env = {k: v for k, v in os.environ.items() if k != 'SHARK_BACKEND'}
    code = FINDERS + "sys.meta_path[:0] = [Refuse(['cyclonedds', 'rclpy'])]\nimport shark_backend\n"
    done = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True, timeout=120,
                          check=False, cwd=ROOT)
    assert done.returncode != 0
    assert 'cyclonedds is refused by the test' in done.stderr


def test_offline_tools_and_types_need_no_dds_and_no_ros() -> None:
    modules = ['shark_types', *(f'shark_bag.{m}' if m != '__init__' else 'shark_bag' for m in OFFLINE)]
    result = import_in_subprocess(modules, refused=['cyclonedds', 'rclpy'], stand_ins=[])
    assert result['loaded'] == []


@pytest.mark.parametrize('module', ON_THE_GRAPH)
def test_graph_tools_reach_ros_only_through_the_seam(module: str) -> None:
    result = import_in_subprocess([f'shark_bag.{module}'], refused=['cyclonedds'],
                                  stand_ins=['rclpy', 'rcl_interfaces'])
    assert result == {'loaded': [], 'backend': 'rclpy'}
