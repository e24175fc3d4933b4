"""Scenario files: TOML, YAML (safe loader, unique keys, bounded aliases) and JSON.

:func:`load_scenario` reads a file (bounded in size), parses it by its extension with
:func:`parse_text` and validates it with :func:`apfnav.world.model.parse_scenario`. Every
failure is a :class:`~apfnav.world.model.ScenarioError` naming the file.
"""

from __future__ import annotations

import json
import os
import stat
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from apfnav.world.model import (
    MAX_DOCUMENT_BYTES,
    MAX_YAML_NODES,
    Scenario,
    ScenarioError,
    parse_scenario,
)

__all__ = ["load_scenario", "parse_text"]


_FORMATS = {".toml": "toml", ".yaml": "yaml", ".yml": "yaml", ".json": "json"}


if TYPE_CHECKING:  # pragma: no cover
    _SafeBase = yaml.SafeLoader
else:  # libyaml's parser when PyYAML has it (faster; it also caps nesting at 1000 levels)
    _SafeBase = yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader


class _UniqueKeySafeLoader(_SafeBase):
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
    if key in sizes:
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


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "unhashable mapping key", key_node.start_mark
            ) from None
        if key in out:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=True)
    return out


_UniqueKeySafeLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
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
    p = Path(path)
    source = str(path)
    if p.is_dir():
        raise ScenarioError("cannot read the file: it is a directory", source=source)
    fmt = _FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ScenarioError(
            f"unknown format {p.suffix or '(no extension)'!r}; expected one of"
            f" {', '.join(_FORMATS)}",
            source=source,
        )
    raw = _read_bounded(p, source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text (byte {err.start})", source=source) from None
    return parse_scenario(parse_text(text, fmt, source=source), source=source)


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
