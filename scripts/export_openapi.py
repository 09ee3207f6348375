"""Write the service's OpenAPI document to openapi/openapi.json (committed; a test checks it)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from service.config import Settings
from service.main import create_app

TARGET = Path(__file__).resolve().parent.parent / "openapi" / "openapi.json"


def document() -> str:
    """Return the OpenAPI document as canonical JSON text."""
    app = create_app(Settings(workers=1))
    return json.dumps(app.openapi(), indent=2, sort_keys=True) + "\n"


if __name__ == "__main__":
    TARGET.parent.mkdir(exist_ok=True)
    TARGET.write_text(document())
    sys.stdout.write(f"wrote {TARGET}\n")
