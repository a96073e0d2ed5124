"""Parameters as rclpy has them: typed values, descriptors with ranges, set callbacks."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from enum import IntEnum
from pathlib import Path
from typing import Any, cast

import numpy as np
import yaml

from shark_backend.dds.arguments import ParameterRule
from shark_backend.dds.messages import message_class
from shark_backend.errors import BackendError

ParameterDescriptor = message_class('rcl_interfaces/msg/ParameterDescriptor')
FloatingPointRange = message_class('rcl_interfaces/msg/FloatingPointRange')
IntegerRange = message_class('rcl_interfaces/msg/IntegerRange')
SetParametersResult = message_class('rcl_interfaces/msg/SetParametersResult')
ParameterValue = message_class('rcl_interfaces/msg/ParameterValue')
ParameterMsg = message_class('rcl_interfaces/msg/Parameter')
PARAM_REL_TOL = 1e-6  # rclpy's tolerance at the ends of a floating-point range and on its steps


class ParameterException(BackendError):
    """Base of the parameter errors; rclpy.exceptions names them the same and words them the same."""


class ParameterNotDeclaredException(ParameterException):
    """Get or set of a parameter that was never declared."""

    def __init__(self, parameters: object) -> None:
        super().__init__(f'Invalid access to undeclared parameter(s): {parameters}')


class ParameterAlreadyDeclaredException(ParameterException):
    """A second declaration of the same name."""

    def __init__(self, parameters: object) -> None:
        super().__init__(f'Parameter(s) already declared: {parameters}')


class InvalidParameterTypeException(ParameterException):
    """A value of the wrong type for the declared parameter."""

    def __init__(self, desired_parameter: Parameter, expected_type: str) -> None:
        name, value, type_ = desired_parameter.name, desired_parameter.value, desired_parameter.type_.name
        super().__init__(f"Trying to set parameter '{name}' to '{value}' of type '{type_}', "
                         f"expecting type '{expected_type}': {name}")


class InvalidParameterValueException(ParameterException):
    """A value outside the descriptor's range, or refused by a set callback."""

    def __init__(self, parameter: str, value: object, reason: str) -> None:
        super().__init__(f'Invalid parameter value ({value}) for parameter. Reason: {reason}: {parameter}')


class Parameter:
    """A named, typed parameter value."""

    class Type(IntEnum):
        """rcl_interfaces/msg/ParameterType values."""

        NOT_SET = 0
        BOOL = 1
        INTEGER = 2
        DOUBLE = 3
        STRING = 4
        BYTE_ARRAY = 5
        BOOL_ARRAY = 6
        INTEGER_ARRAY = 7
        DOUBLE_ARRAY = 8
        STRING_ARRAY = 9

        @classmethod
        def from_parameter_value(cls, value: object) -> Parameter.Type:
            """The type of a Python value, as rclpy infers it."""
            if value is None:
                return cls.NOT_SET
            if isinstance(value, bool):
                return cls.BOOL
            if isinstance(value, int):
                return cls.INTEGER
            if isinstance(value, float):
                return cls.DOUBLE
            if isinstance(value, str):
                return cls.STRING
            if isinstance(value, bytes):
                return cls.BYTE_ARRAY
            if isinstance(value, (list, tuple)):
                for element_type, array in ((bool, cls.BOOL_ARRAY), (int, cls.INTEGER_ARRAY),
                                            (float, cls.DOUBLE_ARRAY), (str, cls.STRING_ARRAY)):
                    if all(isinstance(v, element_type) and (element_type is bool or not isinstance(v, bool))
                           for v in value):
                        return array
            raise TypeError(f"The given value is not one of the allowed types '{value}'.")

        def __str__(self) -> str:
            # rclpy's Type is a plain Enum; its reasons quote types as 'Type.DOUBLE'.
            return f'Type.{self.name}'

    def __init__(self, name: str, type_: Parameter.Type | None = None, value: object = None) -> None:
        self.name = name
        self.type_ = Parameter.Type.from_parameter_value(value) if type_ is None else type_
        self.value = value

    def __repr__(self) -> str:
        return f'Parameter({self.name!r}, {self.type_.name}, {self.value!r})'

    @classmethod
    def from_parameter_msg(cls, param_msg: Any) -> Parameter:
        """From rcl_interfaces/msg/Parameter; raises ValueError for a type number that is no ParameterType."""
        type_ = Parameter.Type(int(param_msg.value.type))
        if type_ is Parameter.Type.NOT_SET:
            return cls(str(param_msg.name), type_, None)
        raw = getattr(param_msg.value, _VALUE_FIELDS[type_])
        value: object
        if type_ is Parameter.Type.BYTE_ARRAY:
            value = np.asarray(raw).astype(np.uint8).tobytes() if not isinstance(raw, bytes) else raw
        elif type_ in _ARRAY_ELEMENTS:
            value = [_ARRAY_ELEMENTS[type_](v) for v in raw]
        else:
            value = raw.item() if isinstance(raw, np.generic) else raw
        return cls(str(param_msg.name), type_, value)

    def get_parameter_value(self) -> Any:
        """rcl_interfaces/msg/ParameterValue."""
        message = ParameterValue(type=int(self.type_))
        if self.type_ is not Parameter.Type.NOT_SET:
            value = self.value
            if self.type_ is Parameter.Type.BYTE_ARRAY:
                value = np.frombuffer(bytes(cast(bytes, value)), dtype=np.uint8)
            setattr(message, _VALUE_FIELDS[self.type_], value)
        return message

    def to_parameter_msg(self) -> Any:
        """rcl_interfaces/msg/Parameter."""
        return ParameterMsg(name=self.name, value=self.get_parameter_value())


_VALUE_FIELDS = {
    Parameter.Type.BOOL: 'bool_value', Parameter.Type.INTEGER: 'integer_value', Parameter.Type.DOUBLE: 'double_value',
    Parameter.Type.STRING: 'string_value', Parameter.Type.BYTE_ARRAY: 'byte_array_value',
    Parameter.Type.BOOL_ARRAY: 'bool_array_value', Parameter.Type.INTEGER_ARRAY: 'integer_array_value',
    Parameter.Type.DOUBLE_ARRAY: 'double_array_value', Parameter.Type.STRING_ARRAY: 'string_array_value',
}
_ARRAY_ELEMENTS: dict[Parameter.Type, type] = {Parameter.Type.BOOL_ARRAY: bool, Parameter.Type.INTEGER_ARRAY: int,
                                               Parameter.Type.DOUBLE_ARRAY: float, Parameter.Type.STRING_ARRAY: str}


def _integer_range_error(name: str, value: int, span: Any) -> str | None:
    low, high = min(span.from_value, span.to_value), max(span.from_value, span.to_value)
    if value in (low, high):
        return None
    if not low < value < high:
        return f'Parameter {name} out of range. Min: {low}, Max: {high}, value: {value}'
    if span.step != 0 and (value - low) % span.step != 0:
        return (f'The parameter value for {name} is not a valid step. '
                f'Min: {low}, max: {high}, value: {value}, step: {span.step}')
    return None


def _floating_point_range_error(name: str, value: float, span: Any) -> str | None:
    low, high = min(span.from_value, span.to_value), max(span.from_value, span.to_value)
    if math.isclose(value, low, rel_tol=PARAM_REL_TOL) or math.isclose(value, high, rel_tol=PARAM_REL_TOL):
        return None
    if not low < value < high:  # NaN fails this too
        return f'Parameter {name} out of range Min: {low}, Max: {high}, value: {value}'
    if span.step != 0.0:
        steps = round((value - low) / span.step)
        if not math.isclose(low + steps * span.step, value, rel_tol=PARAM_REL_TOL):
            return (f'The parameter value for {name} is not close enough to a valid step. '
                    f'Min: {low}, max: {high}, value: {value}, step: {span.step}')
    return None


def check_range(name: str, value: object, descriptor: Any) -> str | None:
    """Why ``value`` breaks the descriptor's range or step, in rclpy's words, or None if it fits."""
    type_ = Parameter.Type.from_parameter_value(value)
    if type_ is Parameter.Type.INTEGER and descriptor.integer_range:
        return _integer_range_error(name, cast(int, value), descriptor.integer_range[0])
    if type_ is Parameter.Type.DOUBLE and descriptor.floating_point_range:
        return _floating_point_range_error(name, cast(float, value), descriptor.floating_point_range[0])
    return None


SetCallback = Callable[[list[Parameter]], Any]


def _flatten(prefix: str, tree: dict[str, Any], out: dict[str, object]) -> None:
    for key, value in tree.items():
        name = f'{prefix}.{key}' if prefix else str(key)
        if isinstance(value, dict):
            _flatten(name, value, out)
        else:
            out[name] = value


def _node_sections(path: Path, tree: dict[str, Any], nodes: list[str], out: dict[str, dict[str, object]]) -> None:
    """Each ``ros__parameters`` block under its node key: the keys above it joined with '/', as rcl does."""
    for key, value in tree.items():
        if not isinstance(value, dict):
            raise ParameterException(f'--params-file {path}: {"/".join([*nodes, str(key)])} is not a node '
                                     'section (expected <node>: ros__parameters: ...)')
        if key == 'ros__parameters':
            if not nodes:
                raise ParameterException(f'--params-file {path}: ros__parameters without a node name above it')
            _flatten('', value, out.setdefault('/'.join(nodes), {}))
        else:
            _node_sections(path, value, [*nodes, str(key)], out)


def params_file_sections(path: Path) -> dict[str, dict[str, object]]:
    """The node keys of a ROS 2 params YAML, in file order, each with its parameters."""
    try:
        with path.open(encoding='utf-8') as stream:
            document = yaml.safe_load(stream) or {}
    except (OSError, yaml.YAMLError) as err:
        raise ParameterException(f'--params-file {path}: {err}') from err
    if not isinstance(document, dict):
        raise ParameterException(f'--params-file {path}: expected a mapping of node names')
    out: dict[str, dict[str, object]] = {}
    _node_sections(path, document, [], out)
    return out


def node_key_matches(key: str, fully_qualified: str) -> bool:
    r"""Whether a params-file node key applies to the node ``fully_qualified``, by rclpy's rule.

    rclpy Jazzy (src/rclpy/node.cpp, ``_populate_node_parameters_from_rcl_params``) puts a
    '/' before a key that lacks one, turns each ``/*`` into ``(/\w+)``, so that ``/*`` is
    one namespace token and ``/**`` any number of them, and needs the whole name to
    match: ``sim_node`` applies to ``/sim_node`` only, ``/**/sim_node`` in any namespace.
    """
    pattern = key if key.startswith('/') else f'/{key}'
    return re.fullmatch(pattern.replace('/*', r'(/\w+)'), fully_qualified, flags=re.ASCII) is not None


def node_overrides(sources: list[Path | ParameterRule], fully_qualified: str) -> dict[str, object]:
    """The overrides that apply to one node, merged as rcl and rclpy merge them.

    rcl reads the ``--params-file`` files and ``-p`` rules in command-line order into one
    table of node keys, each key in the place it first appeared, a later value for the
    same key and name replacing the earlier; ``-p`` rules are filed under ``/**``, or
    under their node prefix (rcl/src/rcl/arguments.c). rclpy walks that table in order and takes the parameters
    of every key that matches the node, later keys overriding earlier ones.
    """
    table: dict[str, dict[str, object]] = {}
    for source in sources:
        if isinstance(source, ParameterRule):
            table.setdefault(source.node, {})[source.name] = source.value
            continue
        for key, values in params_file_sections(source).items():
            table.setdefault(key, {}).update(values)
    out: dict[str, object] = {}
    for key, values in table.items():
        if node_key_matches(key, fully_qualified):
            out.update(values)
    return out
