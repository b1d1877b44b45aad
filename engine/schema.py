"""JSON Schema of the behavior file formats, generated from the pydantic models, for
editors (yaml-language-server) and scripts.

The committed copies in docs/schema/ are regenerated with
``roombactl schema --kind fsm > docs/schema/fsm.schema.json`` (likewise bt); a test
keeps them equal to what this module generates.
"""

from __future__ import annotations

import json
from typing import Any

from .model import MODELS

KINDS = tuple(MODELS)
DIALECT = "https://json-schema.org/draft/2020-12/schema"


def schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of one kind of behavior file (``fsm`` or ``bt``)."""
    from .analysis import CHECKS

    if kind not in MODELS:
        raise ValueError(f"unknown kind {kind!r}; use one of {', '.join(KINDS)}")
    out: dict[str, Any] = {"$schema": DIALECT}
    out.update(MODELS[kind].model_json_schema())
    out["title"] = f"roombactl {kind} behavior"
    # Editors complete and check the names of the checks a file may silence.
    out["properties"]["ignore"]["propertyNames"] = {"enum": list(CHECKS)}
    return out


def schema_text(kind: str) -> str:
    return json.dumps(schema(kind), indent=2, ensure_ascii=False) + "\n"
