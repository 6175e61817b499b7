"""YAML files of mappings, with numbers in exponent notation read as numbers (YAML 1.2)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import yaml


class FileFormatError(ValueError):
    """A file that cannot be read as what it should be; the message names the file."""


class DuplicateKeyError(yaml.YAMLError):
    """A mapping that names one key twice (YAML 1.2 forbids it; PyYAML keeps the last)."""


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader reading 1e4 and 1.0e-3 as numbers (YAML 1.2), not strings, and
    refusing a key given twice in one mapping (which PyYAML would silently let the last win)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                earlier = seen.get(key)
            except TypeError:
                continue
            if earlier is not None:
                raise DuplicateKeyError(
                    f"key {key!r} given twice (lines {earlier + 1} and "
                    f"{key_node.start_mark.line + 1}); give each key once")
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$|"
               r"^[-+]?(?:[0-9][0-9_]*)\.[0-9_]*$|^[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?$|"
               r"^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$"),
    list("-+0123456789."))


def load_yaml(text: str):
    """Parse YAML with numbers in exponent notation read as numbers."""
    return yaml.load(text, Loader=_Loader)


def read_mapping_file(path: Path, kind: str, shape: str,
                      error: type[Exception] = FileFormatError) -> dict:
    """The YAML mapping in ``path``; ``error`` if it is missing, unreadable or not a mapping
    (``kind``: 'case file'; ``shape``: what the mapping should hold, for the message)."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {kind}")
    data = path.read_bytes()
    if b"\x00" in data:
        raise error(f"{path}: a binary file, not a {kind} (YAML text in UTF-8)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); save the {kind} "
                    "as UTF-8") from None
    if not text.strip():
        raise error(f"{path}: empty; a {kind} is a mapping {shape}")
    try:
        raw = load_yaml(text)
    except DuplicateKeyError as exc:
        raise error(f"{path}: {exc}") from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML: {exc}") from None
    if raw is None:
        raise error(f"{path}: holds no YAML content; a {kind} is a mapping {shape}")
    if not isinstance(raw, dict):
        raise error(f"{path}: a {kind} is a mapping {shape}")
    return raw


def first_non_finite(node, path: tuple = ()) -> tuple[str, float] | None:
    """(dotted key, value) of the first NaN or infinite number in a mapping read from YAML
    (``.nan``, ``.inf``), or None. JSON Schema's ``minimum``/``maximum`` let NaN through (every
    comparison with NaN is false), so files are checked for them before their schema."""
    if isinstance(node, float) and not math.isfinite(node):
        return ".".join(str(p) for p in path) or "(top level)", node
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return None
    for key, value in items:
        found = first_non_finite(value, path + (key,))
        if found:
            return found
    return None
