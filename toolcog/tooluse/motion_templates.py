"""The functionality templates each motion's rack objects are matched against.

Learnt templates are read from the template cache (``toolcog learn`` acquires them in
SAPIEN); the examples are the synthetic ones (:func:`toolcog.perception.template.example_template_sets`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from toolcog.errors import ToolcogError

if TYPE_CHECKING:
    from toolcog.perception.template import SurfaceTemplate

#: Where the templates come from: learnt ones, the examples, or both (the union).
TEMPLATE_SOURCES = ("learnt", "example", "both")


def cached_motion_templates(source: str) -> dict[str, list[SurfaceTemplate]]:
    """Per motion, its templates from ``source`` (one of TEMPLATE_SOURCES); a learnt one
    must be cached already (ToolcogError naming the ``toolcog learn`` to run)."""
    # imported on use: the command line reads TEMPLATE_SOURCES without the perception stack
    from toolcog.perception.from_acquisition import load_surface_templates
    from toolcog.perception.template import example_template_sets
    from toolcog.tooluse.perceive_tools import MOTION_TEMPLATES

    if source not in TEMPLATE_SOURCES:
        raise ToolcogError(f"templates: {source!r} is not one of {', '.join(TEMPLATE_SOURCES)}")
    examples = example_template_sets()
    templates: dict[str, list[SurfaceTemplate]] = {}
    for motion, tasks in MOTION_TEMPLATES.items():
        templates[motion] = []
        for task in tasks:
            if source in ("learnt", "both"):
                templates[motion] += load_surface_templates(task)
            if source in ("example", "both") and task in examples:  # no push-sideways example
                templates[motion] += load_surface_templates(f"example:{task}")
    return templates
