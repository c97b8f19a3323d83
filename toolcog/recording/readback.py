"""What a recording holds, read back from its ``.rrd`` file (for tests and checks)."""

from __future__ import annotations

import warnings
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr

from toolcog.errors import ToolcogError


@dataclass
class EntityRows:
    """One entity path of a recording: ``rows`` logged on a timeline, ``static`` rows,
    the ``components`` (``Archetype:field``) seen and the timelines it is on."""

    rows: int = 0
    static: int = 0
    components: set[str] = field(default_factory=set)
    timelines: set[str] = field(default_factory=set)


def read_entities(path: str | Path) -> dict[str, EntityRows]:
    """Every entity path of the recording in ``path`` (``/world/robot/...``) with its rows."""
    file = Path(path)
    if not file.is_file():
        raise ToolcogError(f"no recording {file}")
    entities: dict[str, EntityRows] = defaultdict(EntityRows)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a file without a footer is read whole anyway
        chunks = rr.chunk.RrdReader(file).stream().to_chunks()
    for chunk in chunks:
        entry = entities[chunk.entity_path]
        if chunk.is_static:
            entry.static += chunk.num_rows
        else:
            entry.rows += chunk.num_rows
        entry.timelines.update(chunk.timeline_names)
        names = chunk.to_record_batch().schema.names
        entry.components.update(n for n in names if ":" in n)
    return dict(entities)
