"""mkdocs hook: field tables generated from the committed OpenAPI document.

A page line ``<!-- openapi-fields: Model -->`` becomes a table of ``Model``'s fields in
``openapi/openapi.json`` (name, type, default, description), so the reference pages say
what the service's schema says, never a copy of it that can drift.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

_MARK = re.compile(r"^<!-- openapi-fields: (\w+) -->$", re.M)


def _type(schema: dict[str, Any]) -> str:
    """Say a JSON schema's type in a few words (``number``, ``list of Robot``, ...)."""
    if "$ref" in schema:
        return str(schema["$ref"]).rsplit("/", 1)[-1]
    if "anyOf" in schema or "oneOf" in schema:
        kinds = [_type(s) for s in schema.get("anyOf", schema.get("oneOf", []))]
        return " or ".join(k for k in kinds if k != "null") + (
            " or null" if "null" in kinds else ""
        )
    if "enum" in schema:
        return " / ".join(f"`{v}`" for v in schema["enum"])
    if "const" in schema:
        return f"`{schema['const']}`"
    kind = schema.get("type", "any")
    if kind == "array":
        return f"list of {_type(schema.get('items', {}))}"
    if kind == "object" and isinstance(schema.get("additionalProperties"), dict):
        return f"map to {_type(schema['additionalProperties'])}"
    return str(kind)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def fields_table(doc: dict[str, Any], model: str) -> str:
    """Return the Markdown table of one model's fields."""
    schema = doc["components"]["schemas"][model]
    required = set(schema.get("required", []))
    rows = ["| field | type | default | meaning |", "| --- | --- | --- | --- |"]
    for name, prop in schema.get("properties", {}).items():
        default = "required" if name in required else json.dumps(prop.get("default"))
        rows.append(
            f"| `{name}` | {_cell(_type(prop))} | `{_cell(default)}` | "
            f"{_cell(prop.get('description', ''))} |"
        )
    return "\n".join(rows)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace each ``<!-- openapi-fields: Model -->`` line by that model's table."""
    if not _MARK.search(markdown):
        return markdown
    path = Path(config["config_file_path"]).parent / "openapi" / "openapi.json"
    doc = json.loads(path.read_text(encoding="utf-8"))
    return _MARK.sub(lambda m: fields_table(doc, m.group(1)), markdown)
