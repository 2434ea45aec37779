"""Typed parameters: one declaration gives a default, a YAML key, a check and a doc line.

Every configurable value in crowdbench (scenario fields, planner parameters, scorer
parameters) is a dataclass field declared with :func:`param`. :func:`build` turns a plain
mapping (from YAML or keyword arguments) into that dataclass, and fails with a
:class:`ConfigError` that names the source, the key path and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import re
import reprlib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

import yaml

T = TypeVar("T")

# a file name made of a value (a run name that becomes NAME.pt): no separator, no "..", no
# leading "." or "-", so that it stays in the folder it is written to
FILE_NAME = r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}"


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range.

    The message reads ``SOURCE: KEY.PATH: what is wrong (what is allowed)``.
    """


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a mapping naming a key twice.

    PyYAML keeps the last of two equal keys without a word, so a suite or training config
    that sets ``seed`` twice would run with one of the two values silently; YAML itself
    (1.2, section 3.2.1.1) requires keys to be unique. Keys a merge (``<<``) brings in may
    still be overridden, as YAML allows.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                repeated = key in seen
            except TypeError:  # an unhashable key: PyYAML's own error comes next
                break
            if repeated:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping",
                    node.start_mark,
                    f"found duplicate key {key!r}",
                    key_node.start_mark,
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


def load_yaml(text: str) -> Any:
    """Parse YAML as ``yaml.safe_load`` does (no code is run), refusing repeated keys.

    Raises:
        yaml.YAMLError: the text is not YAML, or a mapping names a key twice; format it
            with :func:`yaml_problem`.
    """
    return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass


def read_yaml(path: str | Path, what: str) -> Any:
    """The YAML file ``path``, a ``what`` (``"training config"``), read as :func:`load_yaml` does.

    Raises:
        ConfigError: one line naming the file: no such file, a directory, not UTF-8 text, or
            not YAML (with the line).
    """
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, not a {what}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        return load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: {yaml_problem(exc)}") from None


def yaml_problem(exc: yaml.YAMLError) -> str:
    """One line for a YAML error: ``line N: invalid YAML: what`` (the line where it is)."""
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}" if mark else "<parse>"
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    return f"{where}: invalid YAML: {problem}"


def param(
    default: Any = dataclasses.MISSING,
    *,
    doc: str,
    unit: str = "",
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    pattern: str | None = None,
    factory: Any = None,
) -> Any:
    """Declare a dataclass field with its documentation, unit and numeric bounds.

    Args:
        default: the default value (docs/definitions.md's where it names one).
        doc: one line saying what the parameter does.
        unit: the unit of the value (``"m"``, ``"s"``, ``"m/s"``, ``""`` for none).
        ge, gt, le, lt: inclusive / exclusive bounds checked by :func:`build`.
        pattern: a regular expression a string value must match in full (:data:`FILE_NAME`
            for a value that names a file).
        factory: a default factory, for mutable defaults.
    """
    meta = {"doc": doc, "unit": unit, "ge": ge, "gt": gt, "le": le, "lt": lt, "pattern": pattern}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def describe(cls: type) -> list[dict[str, Any]]:
    """List a parameter dataclass's fields as dicts (name, type, default, unit, doc)."""
    hints = typing.get_type_hints(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = None
        rows.append(
            {
                "name": f.name,
                "type": _type_name(hints[f.name]),
                "default": default,
                "unit": f.metadata.get("unit", ""),
                "doc": f.metadata.get("doc", ""),
            }
        )
    return rows


def build(cls: type[T], data: Mapping[str, Any] | None, source: str, path: str = "") -> T:
    """Build dataclass ``cls`` from ``data``, checking keys, types and bounds.

    Args:
        cls: a dataclass whose fields were declared with :func:`param`.
        data: the mapping to read; it is never modified.
        source: where the mapping came from (a file name), used in error messages.
        path: the key path of ``data`` inside the source, used in error messages.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: {path or '<top>'}: expected a mapping, got {_kind(data)}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = [k for k in data if k not in fields]
    if unknown:
        raise ConfigError(
            f"{source}: {_join(path, unknown[0])}: unknown key (allowed: "
            f"{', '.join(sorted(fields))})"
        )
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for name, f in fields.items():
        key = _join(path, name)
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{source}: {key}: missing required key")
            continue
        value = _convert(hints[name], data[name], source, key)
        _check_bounds(f, value, source, key)
        values[name] = value
    try:
        obj = cls(**values)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{source}: {path or '<top>'}: {exc}") from None
    return obj


def to_dict(obj: Any) -> Any:
    """Turn a (nested) parameter dataclass into plain dicts, lists and scalars."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def _join(path: str, key: Any) -> str:
    if not isinstance(key, str):
        key = _short(key)
    shown = key if key.isprintable() and key.strip() == key and key else _short(key)
    return f"{path}.{shown}" if path else shown


# a bounded repr: a YAML alias bomb (a few lines that expand to 10^9 items) or a 10 MB string
# is shown in a few dozen characters, never built in full
_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxtuple = _REPR.maxlist = _REPR.maxarray = _REPR.maxdict = 4
_REPR.maxset = _REPR.maxfrozenset = _REPR.maxdeque = 4
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlong = 40


def _short(value: Any, limit: int = 80) -> str:
    """``repr(value)``, bounded in size and in the time it takes."""
    try:
        text = _REPR.repr(value)
    except (ValueError, RecursionError):  # an int past Python's 4300-digit repr limit
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(value: Any) -> str:
    return _short(f"{type(value).__name__} {_short(value)}")


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return " | ".join(repr(a) for a in get_args(tp))
    if origin in (types.UnionType, typing.Union):
        return " | ".join(_type_name(a) for a in get_args(tp))
    if origin is not None:
        inner = ", ".join(_type_name(a) for a in get_args(tp))
        return f"{getattr(origin, '__name__', str(origin))}[{inner}]"
    return getattr(tp, "__name__", str(tp))


def _takes_mapping(tp: Any) -> bool:
    """Whether a YAML mapping is the form of ``tp``: a dataclass or a dict type."""
    return dataclasses.is_dataclass(tp) or get_origin(tp) in (dict, Mapping) or tp is dict


def _convert(tp: Any, value: Any, source: str, key: str) -> Any:
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (types.UnionType, typing.Union):
        if value is None and type(None) in get_args(tp):
            return None  # null is None, before a dataclass member reads it as "all defaults"
        errors = []
        for arg in get_args(tp):
            try:
                return _convert(arg, value, source, key)
            except ConfigError as exc:
                errors.append((arg, str(exc)))
        if isinstance(value, Mapping):
            # one member takes a mapping (``str | PlannerRef``): its error says what is wrong
            # inside it (an unknown key, a bad value), where "expected A | B" would not
            mappings = [e for arg, e in errors if _takes_mapping(arg)]
            if len(mappings) == 1:
                raise ConfigError(mappings[0])
        raise ConfigError(f"{source}: {key}: expected {_type_name(tp)}, got {_kind(value)}")
    if tp is type(None):
        if value is None:
            return None
        raise ConfigError(f"{source}: {key}: expected null, got {_kind(value)}")
    if origin is Literal:
        allowed = get_args(tp)
        if value in allowed and type(value) is type(allowed[allowed.index(value)]):
            return value
        raise ConfigError(
            f"{source}: {key}: expected one of {', '.join(repr(a) for a in allowed)}, "
            f"got {_kind(value)}"
        )
    variants = vars(tp).get("variants") if isinstance(tp, type) else None
    if isinstance(variants, Mapping):
        # a tagged union: the mapping's ``type`` key picks the dataclass
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: {key}: expected a mapping with a 'type' key")
        kind = value.get("type")
        if not isinstance(kind, str) or kind not in variants:
            raise ConfigError(
                f"{source}: {_join(key, 'type')}: expected one of {', '.join(variants)}, "
                f"got {_kind(kind)}"
            )
        rest = {k: v for k, v in value.items() if k != "type"}
        return build(variants[kind], rest, source, key)
    if dataclasses.is_dataclass(tp):
        return build(tp, value, source, key)  # type: ignore[arg-type,type-var]
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{source}: {key}: expected true or false, got {_kind(value)}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(f"{source}: {key}: expected an integer, got {_kind(value)}")
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value):
                raise ConfigError(f"{source}: {key}: expected a finite number, got {_short(value)}")
            return float(value)
        raise ConfigError(f"{source}: {key}: expected a number, got {_kind(value)}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{source}: {key}: expected a string, got {_kind(value)}")
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{source}: {key}: expected a list, got {_kind(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, source, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(
                f"{source}: {key}: expected a list of {len(args)} values, got {len(value)}"
            )
        pairs = enumerate(zip(args, value, strict=True))
        return tuple(_convert(a, v, source, f"{key}[{i}]") for i, (a, v) in pairs)
    if origin is dict:
        kt, vt = get_args(tp)
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: {key}: expected a mapping, got {_kind(value)}")
        return {
            _convert(kt, k, source, key): _convert(vt, v, source, _join(key, k))
            for k, v in value.items()
        }
    raise TypeError(f"unsupported parameter type {tp!r} at {key}")


def _flat(value: Any) -> list[Any]:
    """The scalars of a value and of the tuples nested in it."""
    if isinstance(value, tuple):
        return [x for v in value for x in _flat(v)]
    return [value]


def _check_bounds(f: dataclasses.Field, value: Any, source: str, key: str) -> None:
    meta = f.metadata
    pattern = meta.get("pattern")
    if pattern is not None and isinstance(value, str) and not re.fullmatch(pattern, value):
        raise ConfigError(f"{source}: {key}: must match {pattern}, got {_short(value)}")
    numbers = [v for v in _flat(value) if isinstance(v, (int, float)) and not isinstance(v, bool)]
    for v in numbers:
        for op, bound, ok in (
            (">=", meta.get("ge"), lambda a, b: a >= b),
            (">", meta.get("gt"), lambda a, b: a > b),
            ("<=", meta.get("le"), lambda a, b: a <= b),
            ("<", meta.get("lt"), lambda a, b: a < b),
        ):
            if bound is not None and not ok(v, bound):
                unit = f" {meta['unit']}" if meta.get("unit") else ""
                raise ConfigError(f"{source}: {key}: must be {op} {bound}{unit}, got {_short(v)}")


def check_field(cls: type, name: str, value: Any, source: str, key: str | None = None) -> Any:
    """Check ``value`` as field ``name`` of dataclass ``cls`` would be (type, bounds).

    Returns the converted value. ``key`` names the value in the message (default: ``name``),
    which reads ``SOURCE: KEY: what is wrong``.
    """
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    shown = key or name
    converted = _convert(typing.get_type_hints(cls)[name], value, source, shown)
    _check_bounds(fields[name], converted, source, shown)
    return converted
