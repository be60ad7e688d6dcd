"""ROS 2 message definitions in the concatenated form MCAP's ``ros2msg`` schemas use.

The text of ``pkg/msg/Type`` is its .msg file followed, for every message type it uses
(recursively), by a line of 80 ``=``, ``MSG: pkg/Type`` and that type's .msg file.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path

PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
_SEPARATOR = "=" * 80


def _share_dirs() -> list[Path]:
    prefixes = os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    return [Path(p) / "share" for p in prefixes if p]


def find_msg_file(type_name: str, share_dirs: Iterable[Path] | None = None) -> Path:
    """The .msg file of ``pkg/msg/Type`` (or ``pkg/Type``) in the ament prefixes."""
    package, name = _split(type_name)
    for share in share_dirs if share_dirs is not None else _share_dirs():
        candidate = share / package / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"no .msg file for {type_name} under AMENT_PREFIX_PATH")


def _split(type_name: str) -> tuple[str, str]:
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a message type name: {type_name!r}")


def _dependencies(text: str, package: str) -> list[str]:
    found = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        base = re.sub(r"\[.*\]$", "", field_type)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES:
            continue
        found.append(base if "/" in base else f"{package}/{base}")
    return found


def ros2msg_definition(type_name: str, share_dirs: Iterable[Path] | None = None) -> str:
    """The full ``ros2msg`` schema text of ``type_name``, dependencies included."""
    dirs = list(share_dirs) if share_dirs is not None else _share_dirs()
    package, _ = _split(type_name)
    root = find_msg_file(type_name, dirs).read_text()
    parts = [root.rstrip("\n")]
    seen: set[str] = set()
    pending = _dependencies(root, package)
    while pending:
        dependency = pending.pop(0)
        if dependency in seen:
            continue
        seen.add(dependency)
        dep_package, _ = _split(dependency)
        text = find_msg_file(dependency, dirs).read_text()
        parts.append(f"{_SEPARATOR}\nMSG: {dependency}\n{text.rstrip(chr(10))}")
        pending.extend(_dependencies(text, dep_package))
    return "\n".join(parts) + "\n"
