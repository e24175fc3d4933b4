"""Scenario files: TOML, YAML (safe loader, unique keys, bounded aliases) and JSON.

:func:`load_scenario` reads a file (bounded in size), parses it by its extension with
:func:`parse_text` and validates it with :func:`apfnav.world.model.parse_scenario`. Every
failure is a :class:`~apfnav.world.model.ScenarioError` naming the file.
"""

from __future__ import annotations

import json
import os
import re
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from apfnav.world.model import (
    MAX_DOCUMENT_BYTES,
    MAX_YAML_NODES,
    Scenario,
    ScenarioError,
    _short,
    is_result,
    parse_scenario,
)

__all__ = [
    "MAX_RESULT_HEAD_BYTES",
    "Document",
    "load_document",
    "load_scenario",
    "parse_text",
    "read_bounded",
]


_FORMATS = {".toml": "toml", ".yaml": "yaml", ".yml": "yaml", ".json": "json"}


if TYPE_CHECKING:  # pragma: no cover
    _SafeBase = yaml.SafeLoader
else:  # libyaml's parser when PyYAML has it (faster; it also caps nesting at 1000 levels)
    _SafeBase = yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader


class _UniqueKeySafeLoader(_SafeBase):  # the YAML 1.2 resolvers are set below
    """PyYAML's safe loader, refusing duplicate keys and documents that expand too far.

    Only plain data is constructed (no ``!!python/...`` tags: they are errors). An alias is
    a reference to a node already read; a document whose aliases would expand to more than
    :data:`MAX_YAML_NODES` nodes, or that refers to itself, is refused before anything is
    constructed.
    """

    def get_single_node(self) -> yaml.Node | None:
        node = super().get_single_node()
        if node is not None:
            _expanded_size(node, {}, set())
        return node


def _expanded_size(node: yaml.Node, sizes: dict[int, int], open_: set[int]) -> int:
    key = id(node)
    if key in sizes:  # a node met again: an alias
        return sizes[key]
    if key in open_:
        raise yaml.composer.ComposerError(
            None, None, "an alias refers to the node that contains it", node.start_mark
        )
    open_.add(key)
    size = 1
    if isinstance(node, yaml.SequenceNode):
        for child in node.value:
            size += _expanded_size(child, sizes, open_)
    elif isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            size += _expanded_size(k, sizes, open_) + _expanded_size(v, sizes, open_)
    if size > MAX_YAML_NODES:
        raise yaml.composer.ComposerError(
            None,
            None,
            f"aliases expand the document beyond {MAX_YAML_NODES} nodes",
            node.start_mark,
        )
    open_.discard(key)
    sizes[key] = size
    return size


_MERGE_TAG = "tag:yaml.org,2002:merge"


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    # keys merged in with ``<<`` come first and may be overridden by the mapping's own keys;
    # the mapping's own keys must be unique
    own = sum(1 for k, _ in node.value if k.tag != _MERGE_TAG)
    loader.flatten_mapping(node)
    merged = len(node.value) - own
    out: dict[Any, Any] = {}
    own_keys: set[Any] = set()
    for at, (key_node, value_node) in enumerate(node.value):
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "unhashable mapping key", key_node.start_mark
            ) from None
        if at >= merged:
            if key in own_keys:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {_short(key)}", key_node.start_mark
                )
            own_keys.add(key)
        out[key] = loader.construct_object(value_node, deep=True)
    return out


_UniqueKeySafeLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
)

# YAML 1.2 (core schema) for plain scalars: only true/false are booleans, ``1e-3`` is a
# number, dates and ``yes``/``no``/``on``/``off`` are strings. Forms that YAML 1.1 reads as
# another number than they seem (``0100`` octal, ``0x10``, ``1:40`` sexagesimal) are refused.
_AMBIGUOUS_TAG = "tag:apfnav,2026:ambiguous-number"
_DIGITS = list("-+0123456789")
_UniqueKeySafeLoader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in (
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", list("tTfF")),
    ("tag:yaml.org,2002:int", r"^[-+]?(?:0|[1-9][0-9]*)$", _DIGITS),
    (
        _AMBIGUOUS_TAG,
        r"^[-+]?(?:0[0-9_]+|0[xXoObB][0-9a-fA-F_]*|[0-9][0-9_]*(?::[0-9_]+)+(?:\.[0-9_]*)?)$",
        _DIGITS,
    ),
    (
        "tag:yaml.org,2002:float",
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        [*_DIGITS, "."],
    ),
    (_MERGE_TAG, r"^(?:<<)$", ["<"]),
):
    _UniqueKeySafeLoader.add_implicit_resolver(_tag, re.compile(_pattern), _first)


def _construct_ambiguous(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    text = str(node.value)
    raise yaml.constructor.ConstructorError(
        None,
        None,
        f"{_short(text)} is ambiguous (YAML 1.1 reads it as an octal, hexadecimal or"
        " base-60 number); write the number in decimal without leading zeros, or quote it",
        node.start_mark,
    )


_UniqueKeySafeLoader.add_constructor(_AMBIGUOUS_TAG, _construct_ambiguous)

_DECIMAL = re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$")


def _construct_int(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    # also for an explicit ``!!int``: decimal only (YAML 1.1 would read ``!!int 0100`` as 64)
    if isinstance(node, yaml.ScalarNode) and not _DECIMAL.match(str(node.value)):
        return _construct_ambiguous(loader, node)
    return loader.construct_yaml_int(node)  # type: ignore[arg-type]


def _construct_bool(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    # also for an explicit ``!!bool``: true or false only (YAML 1.1 also takes yes, on, ...)
    value = str(node.value)
    if value.lower() not in ("true", "false"):
        raise yaml.constructor.ConstructorError(
            None, None, f"{_short(value)} is not a boolean; write true or false", node.start_mark
        )
    return value.lower() == "true"


_UniqueKeySafeLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_UniqueKeySafeLoader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)


def _count_nodes(text: str) -> None:
    # before composing anything: refuse a document of more than MAX_YAML_NODES nodes as
    # written (each scalar, sequence and mapping; aliases are checked once composed)
    count = 0
    for event in yaml.parse(text, Loader=_SafeBase):
        if isinstance(event, yaml.NodeEvent) and not isinstance(event, yaml.AliasEvent):
            count += 1
            if count > MAX_YAML_NODES:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"the document has more than {MAX_YAML_NODES} nodes",
                    event.start_mark,  # type: ignore[arg-type]
                )


def _json_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r}")
        out[k] = v
    return out


def parse_text(text: str, fmt: str, *, source: str) -> Any:
    """Parse the text of a scenario file in one of the formats, without validating it.

    Parameters
    ----------
    text : str
        File contents.
    fmt : {"toml", "yaml", "json"}
        Format.
    source : str
        Where it came from, for error messages.

    Returns
    -------
    Any
        The parsed document.

    Raises
    ------
    ScenarioError
        If the text is empty or not valid in that format.
    """
    if not text.strip():
        raise ScenarioError("the file is empty", source=source)
    try:
        if fmt == "toml":
            return tomllib.loads(text)
        if fmt == "json":
            return json.loads(text, object_pairs_hook=_json_pairs)
        _count_nodes(text)
        return yaml.load(
            text, Loader=_UniqueKeySafeLoader
        )  # a safe loader: constructs plain data only
    except RecursionError:
        raise ScenarioError("document nested too deeply", source=source) from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, yaml.YAMLError, ValueError) as err:
        reason = " ".join(_syntax_reason(err).split())
        raise ScenarioError(f"not valid {fmt.upper()}: {reason}", source=source) from None


def _syntax_reason(err: Exception) -> str:
    # PyYAML's own text quotes the offending lines; keep its problem and position only
    if isinstance(err, yaml.MarkedYAMLError) and err.problem:
        mark = err.problem_mark
        where = f" (at line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        context = f"{err.context}: " if err.context else ""
        return f"{context}{err.problem}{where}"
    return str(err)


#: Most of a large result JSON read to find its ``apfnav_version`` and ``parameters``.
MAX_RESULT_HEAD_BYTES = 4 * MAX_DOCUMENT_BYTES
_HEAD_START = re.compile(r'\s*\{\s*"apfnav_version"\s*:\s*')
_HEAD_NEXT = re.compile(r'\s*,\s*"parameters"\s*:\s*')


@dataclass(frozen=True)
class Document:
    """A scenario file as read: the scenario, and what a result file recorded.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario (a result's ``parameters``).
    recorded : dict or None
        The whole result document, for a result file read in full; ``None`` for a scenario.
    head_only : bool
        A result file larger than :data:`MAX_DOCUMENT_BYTES`: only its ``apfnav_version`` and
        ``parameters`` were read (they come first); ``recorded`` then holds those two.
    """

    scenario: Scenario
    recorded: dict[str, Any] | None = None
    head_only: bool = False


def _result_head(p: Path, source: str, size: int) -> Document:
    # a result JSON larger than the cap: read its two leading keys, and nothing else
    try:
        with open(p, "rb") as fh:
            head = fh.read(MAX_RESULT_HEAD_BYTES).decode("utf-8", "ignore")
    except OSError as err:
        raise ScenarioError(f"cannot read the file: {err.strerror or err}", source=source) from None
    decoder = json.JSONDecoder(object_pairs_hook=_json_pairs)
    try:
        start = _HEAD_START.match(head)
        if start is None:
            raise ValueError
        version, end = decoder.raw_decode(head, start.end())
        after = _HEAD_NEXT.match(head, end)
        if after is None:
            raise ValueError
        parameters, _ = decoder.raw_decode(head, after.end())
    except ValueError:
        raise ScenarioError(
            f"the file is too large ({size} bytes; at most {MAX_DOCUMENT_BYTES}, or a result"
            " JSON of apfnav whose apfnav_version and parameters come first)",
            source=source,
        ) from None
    doc = {"apfnav_version": version, "parameters": parameters}
    return Document(parse_scenario(doc, source=source), doc, head_only=True)


def load_document(path: str | Path) -> Document:
    """Read a scenario file, or a result file apfnav wrote, for a run or a replay.

    A result JSON of any size can be replayed: one larger than :data:`MAX_DOCUMENT_BYTES`
    is read only up to the end of its ``parameters`` (at most :data:`MAX_RESULT_HEAD_BYTES`).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Document
        The scenario and, for a result, what it recorded.

    Raises
    ------
    ScenarioError
        As :func:`load_scenario`.
    """
    p = Path(path)
    source = str(path)
    try:
        info = os.stat(p)
    except OSError as err:
        raise ScenarioError(f"cannot read the file: {err.strerror or err}", source=source) from None
    if stat.S_ISDIR(info.st_mode):
        raise ScenarioError("cannot read the file: it is a directory", source=source)
    fmt = _format_of(p, source)
    if fmt == "json" and stat.S_ISREG(info.st_mode) and info.st_size > MAX_DOCUMENT_BYTES:
        return _result_head(p, source, info.st_size)
    raw = _read_bounded(p, source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text (byte {err.start})", source=source) from None
    data = parse_text(text, fmt, source=source)
    scenario = parse_scenario(data, source=source)
    return Document(scenario, dict(data) if is_result(data) else None)


def _format_of(p: Path, source: str) -> str:
    fmt = _FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ScenarioError(
            f"unknown format {p.suffix or '(no extension)'!r}; expected one of"
            f" {', '.join(_FORMATS)}",
            source=source,
        )
    return fmt


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file (``.toml``, ``.yaml``/``.yml`` or ``.json``).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is in none of the formats or is not a valid scenario.
    """
    return load_document(path).scenario


def read_bounded(path: str | Path, *, source: str | None = None) -> bytes:
    """The bytes of a regular file of at most :data:`MAX_DOCUMENT_BYTES`.

    Never blocks on a FIFO, never reads a device or a directory, never reads more than the
    limit (a file that grows while read is refused too).

    Parameters
    ----------
    path : str or Path
        The file.
    source : str, optional
        How error messages name it (default: the path).

    Returns
    -------
    bytes
        Its contents.

    Raises
    ------
    ScenarioError
        If it is not a regular file, cannot be read or is too large, naming it.
    """
    return _read_bounded(Path(path), str(path) if source is None else source)


def _read_bounded(p: Path, source: str) -> bytes:
    # a regular file of at most MAX_DOCUMENT_BYTES (never blocks on a FIFO or reads a device)
    limit = MAX_DOCUMENT_BYTES
    try:
        info = os.stat(p)
        if not stat.S_ISREG(info.st_mode):
            kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
            raise ScenarioError(f"cannot read the file: it is {kind}", source=source)
        if info.st_size > limit:
            raise ScenarioError(
                f"the file is too large ({info.st_size} bytes; at most {limit})", source=source
            )
        with open(p, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as err:
        raise ScenarioError(f"cannot read the file: {err.strerror or err}", source=source) from None
    if len(raw) > limit:
        raise ScenarioError(f"the file is too large (more than {limit} bytes)", source=source)
    return raw
