"""A strict YAML reader for configs and ``--set`` values.

PyYAML's safe loader follows YAML 1.1, which a config author does not expect in three
ways that this loader changes:

* numbers: ``1e-3`` and ``-1e3`` (no dot) are floats, as in YAML 1.2 and JSON, not text;
  integers are decimal (``011`` is eleven, not octal nine; ``0x``/``0o`` prefixes as in
  YAML 1.2), and ``1:30`` is text, not sexagesimal ninety;
* duplicate keys: an error naming the key path and both lines, not the last one silently;
* aliases: a document whose aliases expand to more than :data:`MAX_NODES` values (the
  "billion laughs") is refused before anything walks it, and one nested deeper than
  :data:`MAX_DEPTH` too.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

MAX_NODES = 200_000
"""Values a config may expand to (aliases counted each time they are used); the largest
config of the project has a few hundred."""

MAX_DEPTH = 50
"""Nesting a config may have (the deepest of the project has 5)."""

INT_12 = re.compile(r"^(?:[-+]?[0-9][0-9_]*|0o[0-7_]+|0x[0-9a-fA-F_]+)$")
FLOAT_12 = re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)[eE][-+]?[0-9]+
                          |[-+]?(?:[0-9][0-9_]*)?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                          |[-+]?[0-9][0-9_]*\.
                          |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)


class YAMLProblem(ValueError):
    """A structural problem of a document: ``path`` the key path ('' for the root)."""

    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path, self.message = path, message


class StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats (see the module docstring)."""


NUMBERS = ("tag:yaml.org,2002:float", "tag:yaml.org,2002:int")
StrictLoader.yaml_implicit_resolvers = {
    key: [(tag, rx) for tag, rx in resolvers if tag not in NUMBERS]
    for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
StrictLoader.add_implicit_resolver("tag:yaml.org,2002:int", INT_12, list("-+0123456789"))
StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", FLOAT_12,
                                   list("-+0123456789."))


def _int_12(loader: StrictLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node)).replace("_", "")
    if text[:2] in ("0x", "0o"):
        return int(text, 16 if text[1] == "x" else 8)
    return int(text, 10)


StrictLoader.add_constructor("tag:yaml.org,2002:int", _int_12)


def _check(node: yaml.Node, path: str, budget: dict[int, int], depth: int = 0) -> int:
    """The number of values ``node`` expands to (memoised per node, so shared aliases cost
    one walk); raises on duplicate keys, on a budget overrun and on deep nesting."""
    if id(node) in budget:
        return budget[id(node)]
    if depth > MAX_DEPTH:
        raise YAMLProblem(path, f"nests deeper than {MAX_DEPTH} levels; a config needs a few")
    size = 1
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key, value in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else "?"
            where = f"{path}.{name}" if path else str(name)
            if isinstance(key, yaml.ScalarNode):
                if name in seen:
                    raise YAMLProblem(where, f"duplicate key (lines {seen[name]} and "
                                             f"{key.start_mark.line + 1}); keep one")
                seen[name] = key.start_mark.line + 1
            size += _check(value, where, budget, depth + 1)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            size += _check(item, f"{path}[{i}]", budget, depth + 1)
    budget[id(node)] = size
    if size > MAX_NODES:
        raise YAMLProblem(path, f"expands to more than {MAX_NODES} values (through YAML "
                                f"aliases?); a config needs far fewer")
    return size


def parse(text: str) -> Any:
    """The document in ``text``, read strictly; raises yaml.YAMLError or YAMLProblem."""
    loader = StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check(node, "", {})
        return loader.construct_document(node)
    except RecursionError:  # the parser itself recurses per level of nesting
        raise YAMLProblem("", f"nests deeper than {MAX_DEPTH} levels; a config needs a "
                              f"few") from None
    finally:
        loader.dispose()
