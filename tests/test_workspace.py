"""The workspace's ROS 2 anatomy: packages, interfaces and a real colcon build."""

from __future__ import annotations

import ast
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from configparser import ConfigParser
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / 'src'
PYTHON_PACKAGES = ('shark_description', 'shark_sim', 'shark_control', 'shark_backend', 'shark_bag',
                   'shark_types')
EXECUTABLES = {'shark_description': ['urdf'], 'shark_sim': ['reproduce', 'calibrate', 'turning', 'launch'],
               'shark_bag': ['repair', 'identify']}
NODES = {'shark_sim': ['sim_node', 'mission_node'], 'shark_control': ['gait_node', 'barycenter_node'],
         'shark_bag': ['recorder_node']}


def manifest(package: str) -> ET.Element:
    return ET.parse(SRC / package / 'package.xml').getroot()


@pytest.mark.parametrize('package', [*PYTHON_PACKAGES, 'shark_interfaces'])
def test_package_xml_format_3(package: str) -> None:
    root = manifest(package)
    assert root.get('format') == '3'
    assert root.findtext('name') == package
    assert root.findtext('license')
    assert root.find('maintainer') is not None


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_ament_python_anatomy(package: str) -> None:
    root = manifest(package)
    assert root.findtext('export/build_type') == 'ament_python'
    assert (SRC / package / 'resource' / package).is_file()
    assert (SRC / package / package / '__init__.py').is_file()
    config = ConfigParser()
    config.read(SRC / package / 'setup.cfg')
    assert config['develop']['script_dir'] == f'$base/lib/{package}'
    assert config['install']['install_scripts'] == f'$base/lib/{package}'


# The rosdep key each third-party import needs. ROS packages are keys of Jazzy's distribution.yaml;
# the others resolve through ros/rosdistro's rosdep/python.yaml (checked at 8468e88c, 2026-08-22).
IMPORT_KEYS = {
    'numpy': 'python3-numpy', 'numba': 'python3-numba', 'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
    'PIL': 'python3-pil', 'rosbags': 'python3-rosbags-pip',  # pip: no Debian or Ubuntu package
    'mcap': 'mcap-ros2-support',  # pip: rosdistro has no key for mcap alone; this one's package requires it
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces', 'ament_index_python': 'ament_index_python',
    'launch': 'launch', 'launch_ros': 'launch_ros', 'scipy': 'python3-scipy',
}
# Imported, but deliberately without a key: pip's cyclonedds serves the DDS backend only, where ROS is
# absent; beside rclpy (and rmw_cyclonedds' own libddsc) it must never be installed or loaded.
UNDECLARED = {'cyclonedds'}
# Imported, and without a key to declare: rosdistro's rosdep/python.yaml (8468e88c) has none for dask or
# distributed; pyproject installs dask[distributed] from PyPI, shark_sim's package.xml says so.
UNDECLARED |= {'dask'}
# Every non-workspace key the manifests use, and where rosdep resolves it.
ROSDEP_KEYS = {
    **dict.fromkeys(('python3-numpy', 'python3-yaml', 'python3-matplotlib', 'python3-pytest', 'python3-numba',
                     'python3-pil', 'python3-rosbags-pip', 'mcap-ros2-support', 'python3-scipy'), 'rosdep/python.yaml'),
    **dict.fromkeys(('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'rosgraph_msgs', 'std_msgs', 'sensor_msgs',
                     'nav_msgs', 'geometry_msgs', 'tf2_msgs', 'robot_state_publisher', 'launch', 'launch_ros',
                     'ament_index_python', 'ros2bag', 'rosbag2_storage_mcap', 'ament_cmake',
                     'rosidl_default_generators', 'rosidl_default_runtime', 'ament_lint_auto', 'ament_lint_common'),
                    'jazzy/distribution.yaml'),
}


def imported_modules(package: str) -> dict[str, str]:
    """Top-level modules the package's Python (modules and launch files) imports, each with one file."""
    files = [*(SRC / package / package).rglob('*.py'), *(SRC / package).glob('launch/*.py')]
    found: dict[str, str] = {}
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split('.')[0]
                if top not in sys.stdlib_module_names and top != '__future__':
                    found.setdefault(top, str(path.relative_to(SRC)))
    return found


def declared(package: str) -> set[str]:
    return {e.text or '' for e in manifest(package).iter() if e.tag.endswith('depend')}


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_declared_dependencies_cover_the_imports(package: str) -> None:
    keys = declared(package)
    for module, where in imported_modules(package).items():
        if module == package or module in UNDECLARED:
            continue
        key = module if module in PYTHON_PACKAGES else IMPORT_KEYS.get(module)
        assert key is not None, f'{where} imports {module}, which has no rosdep key in IMPORT_KEYS'
        assert key in keys, f'{where} imports {module} but {package}/package.xml lacks {key}'


def test_launch_file_commands_are_declared() -> None:
    # shark.launch.py runs `ros2 bag record -s mcap`: the verb and the storage plugin are packages of their own.
    launch = (SRC / 'shark_sim' / 'launch' / 'shark.launch.py').read_text(encoding='utf-8')
    assert "'ros2', 'bag', 'record', '-s', 'mcap'" in launch
    assert {'ros2bag', 'rosbag2_storage_mcap'} <= declared('shark_sim')


@pytest.mark.parametrize('package', [*PYTHON_PACKAGES, 'shark_interfaces'])
def test_every_key_resolves(package: str) -> None:
    for key in declared(package):
        assert key in ROSDEP_KEYS or key in PYTHON_PACKAGES or key == 'shark_interfaces', \
            f'{package}/package.xml: {key} is no workspace package and no key checked against rosdistro'


def test_interfaces_package_is_rosidl() -> None:
    root = manifest('shark_interfaces')
    assert root.findtext('export/build_type') == 'ament_cmake'
    assert root.findtext('member_of_group') == 'rosidl_interface_packages'
    cmake = (SRC / 'shark_interfaces' / 'CMakeLists.txt').read_text(encoding='utf-8')
    for msg in (SRC / 'shark_interfaces' / 'msg').glob('*.msg'):
        assert f'"msg/{msg.name}"' in cmake


def test_messages_parse_and_hash() -> None:
    store = get_typestore(Stores.ROS2_JAZZY)
    for msg in sorted((SRC / 'shark_interfaces' / 'msg').glob('*.msg')):
        store.register(get_types_from_msg(msg.read_text(encoding='utf-8'), f'shark_interfaces/msg/{msg.stem}'))
    gait = store.types['shark_interfaces/msg/GaitCommand']
    assert [name for name in gait.__dataclass_fields__ if not name.startswith('__')] == [
        'header', 'frequency', 'offset', 'pectoral_fin_angle', 'enable']
    state = store.types['shark_interfaces/msg/BarycenterState']
    assert {'position', 'target', 'velocity', 'moving', 'at_limit', 'homed'} <= set(state.__dataclass_fields__)
    for name in ('GaitCommand', 'BarycenterCommand', 'BarycenterState'):
        assert store.hash_rihs01(f'shark_interfaces/msg/{name}').startswith('RIHS01_')


@pytest.mark.slow
def test_colcon_builds_and_installs_executables(tmp_path: Path, dds_env: dict[str, str]) -> None:
    colcon = shutil.which('colcon', path=str(Path(sys.executable).parent))
    assert colcon is not None, 'colcon-core is a test dependency'
    workspace = tmp_path / 'ws'
    shutil.copytree(SRC, workspace / 'src', ignore=shutil.ignore_patterns('__pycache__', '*.egg-info'))
    env = {k: v for k, v in dds_env.items() if not k.startswith(('AMENT_', 'COLCON_'))}
    subprocess.run([colcon, 'build', '--packages-ignore', 'shark_interfaces', '--event-handlers', 'console_direct-'],
                   cwd=workspace, env=env, check=True, timeout=600, capture_output=True)
    install = workspace / 'install'
    for package in PYTHON_PACKAGES:
        share = install / package / 'share' / package
        assert (share / 'package.xml').is_file()
        assert (install / package / 'share' / 'ament_index' / 'resource_index' / 'packages' / package).is_file()
    assert (install / 'shark_description' / 'share' / 'shark_description' / 'config' / 'shark.yaml').is_file()
    assert (install / 'shark_description' / 'share' / 'shark_description' / 'urdf' / 'shark.urdf').is_file()
    assert (install / 'shark_description' / 'share' / 'shark_description' / 'launch'
            / 'description.launch.py').is_file()
    assert (install / 'shark_sim' / 'share' / 'shark_sim' / 'config' / 'experiments.yaml').is_file()
    # Where `ros2 run <package> <executable>` looks: install/<pkg>/lib/<pkg>/<exe>.
    site = [str(p) for p in install.glob('*/lib/python3*/site-packages')]
    # shark_interfaces is ament_cmake: here its .msg files go where rosidl installs them.
    interfaces = tmp_path / 'interfaces'
    shutil.copytree(SRC / 'shark_interfaces' / 'msg', interfaces / 'share' / 'shark_interfaces' / 'msg')
    marker = interfaces / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'shark_interfaces'
    marker.parent.mkdir(parents=True)
    marker.touch()
    prefixes = [str(p) for p in sorted(install.iterdir()) if p.is_dir()] + [str(interfaces)]
    # The build's own packages first; under rclpy the ROS underlay stays reachable behind them.
    inherited = {key: [p for p in dds_env.get(key, '').split(os.pathsep) if p] for key in ('PYTHONPATH',
                                                                                          'AMENT_PREFIX_PATH')}
    run_env = {**env, 'PYTHONPATH': os.pathsep.join([*site, *inherited['PYTHONPATH']]),
               'AMENT_PREFIX_PATH': os.pathsep.join([*prefixes, *inherited['AMENT_PREFIX_PATH']])}
    for package, names in EXECUTABLES.items():
        for name in names:
            exe = install / package / 'lib' / package / name
            assert exe.is_file(), exe
            assert os.access(exe, os.X_OK), exe
            done = subprocess.run([sys.executable, str(exe), '--help'], env=run_env, capture_output=True,
                                  text=True, timeout=120, check=False)
            assert done.returncode == 0, done.stderr
            assert 'usage:' in done.stdout
    # The installed URDF generator reads the installed parameter file, not the checkout's.
    urdf = subprocess.run([sys.executable, str(install / 'shark_description' / 'lib' / 'shark_description' / 'urdf')],
                          env=run_env, capture_output=True, text=True, timeout=120, check=True)
    assert urdf.stdout == (SRC / 'shark_description' / 'urdf' / 'shark.urdf').read_text(encoding='utf-8')

    # The nodes start from where `ros2 run` finds them, take --ros-args, and exit cleanly.
    sim = install / 'shark_sim' / 'lib' / 'shark_sim' / 'sim_node'
    done = subprocess.run([sys.executable, str(sim), '--ros-args', '-r', '__ns:=/installed',
                           '-p', 'real_time:=false', '-p', 'duration:=0.5'],
                          env=run_env, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert 'reached the duration of 0.5 s' in done.stderr
    for package, names in NODES.items():
        for name in names:
            exe = install / package / 'lib' / package / name
            process = subprocess.Popen([sys.executable, str(exe), '--ros-args', '-r', '__ns:=/installed'],
                                       env=run_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                       cwd=tmp_path)  # the recorder writes bags/ here
            try:
                time.sleep(3.0)
                assert process.poll() is None, process.communicate()[1]
                process.send_signal(signal.SIGINT)
                _, err = process.communicate(timeout=10)
            finally:
                if process.poll() is None:
                    process.kill()
            assert process.returncode == 0, (name, err)
