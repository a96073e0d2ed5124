"""The ``--ros-args`` command line and ROS 2 name resolution.

Supports what users type: ``-p name:=value`` / ``--param`` (``node:name:=value`` for
one node), ``--params-file FILE``,
``-r from:=to`` / ``--remap`` (``node:from:=to`` for one node), ``-r __ns:=/ns``,
``-r __node:=name``, ``--log-level LEVEL``; ``--`` ends the ROS arguments.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from shark_backend.errors import BackendError

_NAME_TOKEN = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*$')


class ArgumentError(BackendError):
    """A malformed ``--ros-args`` command line or name."""


@dataclass(frozen=True)
class Remap:
    """One remapping rule, optionally for one node only."""

    source: str
    target: str
    node: str | None = None


@dataclass(frozen=True)
class ParameterRule:
    """``-p name:=value``: one parameter for every node of the process, or for ``node`` (``-p node:name:=value``)."""

    name: str
    value: object
    node: str = '/**'  # a node key, as in a params file


@dataclass
class RosArguments:
    """What ``--ros-args`` set, and the arguments left for the program."""

    # --params-file paths and -p rules in command-line order: the order decides which value wins.
    parameter_sources: list[Path | ParameterRule] = field(default_factory=list)
    remaps: list[Remap] = field(default_factory=list)
    namespace: str | None = None
    node_name: str | None = None
    log_level: str | None = None
    remaining: list[str] = field(default_factory=list)


def _assignment(text: str, flag: str) -> tuple[str, str]:
    if ':=' not in text:
        raise ArgumentError(f'{flag} {text!r}: expected name:=value')
    name, value = text.split(':=', 1)
    return name, value


def parse_ros_arguments(argv: list[str]) -> RosArguments:
    """Split ``argv`` (program name first) into ROS arguments and the rest."""
    out = RosArguments()
    inside = False
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg == '--ros-args':
            inside = True
        elif inside and arg == '--':
            inside = False
        elif inside and arg in ('-p', '--param', '-r', '--remap', '--params-file', '--log-level'):
            if i + 1 >= len(argv):
                raise ArgumentError(f'{arg}: missing its value')
            value = argv[i + 1]
            i += 1
            if arg in ('-p', '--param'):
                name, text = _assignment(value, arg)
                parsed = yaml.safe_load(text) if text else ''
                node, _, scoped = name.partition(':')
                # As rcl's lexer: a name token and a colon before the parameter's name make a node prefix.
                prefixed = bool(scoped) and _NAME_TOKEN.match(node) is not None
                out.parameter_sources.append(ParameterRule(scoped, parsed, node) if prefixed
                                             else ParameterRule(name, parsed))
            elif arg == '--params-file':
                out.parameter_sources.append(Path(value))
            elif arg == '--log-level':
                out.log_level = value.split(':=')[-1].upper()
            else:
                source, target = _assignment(value, arg)
                node = None
                if source.count(':') == 1 and not source.startswith('/'):
                    node, source = source.split(':')
                if source == '__ns':
                    out.namespace = target
                elif source in {'__node', '__name'}:
                    out.node_name = target
                else:
                    out.remaps.append(Remap(source, target, node))
        elif inside:
            raise ArgumentError(f'unknown ROS argument {arg!r}')
        else:
            out.remaining.append(arg)
        i += 1
    return out


def validate_node_name(name: str) -> None:
    """Node names: letters, digits and underscores, not starting with a digit."""
    if not _NAME_TOKEN.match(name):
        raise ArgumentError(f'invalid node name {name!r}: use letters, digits and _, not starting with a digit')


def normalize_namespace(namespace: str) -> str:
    """``ns`` -> ``/ns``; ``/`` stays; no trailing slash."""
    if not namespace or namespace == '/':
        return '/'
    namespace = '/' + namespace.strip('/')
    for token in namespace[1:].split('/'):
        if not _NAME_TOKEN.match(token):
            raise ArgumentError(f'invalid namespace {namespace!r}')
    return namespace


def expand_name(name: str, namespace: str, node_name: str) -> str:
    """Fully qualified topic name: ``/abs``, ``rel`` -> ``/ns/rel``, ``~/x`` -> ``/ns/node/x``."""
    if name.startswith('~'):
        private = f'{namespace.rstrip("/")}/{node_name}'
        name = private + name[1:]
    elif not name.startswith('/'):
        name = f'{namespace.rstrip("/")}/{name}'
    tokens = name[1:].split('/')
    if not all(_NAME_TOKEN.match(t) for t in tokens):
        raise ArgumentError(f'invalid topic name {name!r}')
    return name


def resolve_topic(name: str, namespace: str, node_name: str, remaps: list[Remap]) -> str:
    """Expand ``name`` and apply the first matching remapping rule."""
    expanded = expand_name(name, namespace, node_name)
    for rule in remaps:
        if rule.node not in (None, node_name):
            continue
        if expand_name(rule.source, namespace, node_name) == expanded:
            return expand_name(rule.target, namespace, node_name)
    return expanded
