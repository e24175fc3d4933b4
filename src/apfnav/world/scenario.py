"""Scenarios: the validated model (:mod:`apfnav.world.model`) and its files
(:mod:`apfnav.world.files`), in one namespace.

This is the module that ``apfnav.scenario`` names (the path of version 0.1).
"""

from __future__ import annotations

from apfnav.world.files import load_scenario, parse_text
from apfnav.world.model import (
    LIMIT,
    MAX_DOCUMENT_BYTES,
    MAX_INTERACTIONS,
    MAX_YAML_NODES,
    Detection,
    Forces,
    Goal,
    Obstacle,
    Robot,
    Scenario,
    ScenarioError,
    check_float32,
    is_result,
    parse_scenario,
)

__all__ = [
    "LIMIT",
    "MAX_DOCUMENT_BYTES",
    "MAX_INTERACTIONS",
    "MAX_YAML_NODES",
    "Detection",
    "Forces",
    "Goal",
    "Obstacle",
    "Robot",
    "Scenario",
    "ScenarioError",
    "check_float32",
    "is_result",
    "load_scenario",
    "parse_scenario",
    "parse_text",
]
