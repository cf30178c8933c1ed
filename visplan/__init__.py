"""visplan: visibility-based planning of sensor control strategies.

An implementation of Briggs & Donald, "Visibility-Based Planning of Sensor Control Strategies"
(Algorithmica 26, 2000): where a sensor can stand so that a polygonal target is completely or
partially visible, with sensor position and aim uncertainty, and the EDR placements from which
goal and failure are recognizable and never confused.

Units are metres and radians in a world frame with x right, y up (docs/architecture.md).
People see degrees only on the command line and in its printed output.

The names below load their submodule on first use (a module ``__getattr__``, PEP 562), so that
``import visplan`` and ``visplan --help`` do not pay for numpy, shapely and OpenCV until a
function needs them.

Examples
--------
>>> import visplan
>>> visplan.load_scene("cornell_lab").name
'cornell-robotics-lab'
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Where each public name lives: the submodule is imported when the name is first asked for.
_HOMES: dict[str, str] = {
    "CompleteVisibility": "complete_visibility",
    "complete_visibility": "complete_visibility",
    "complete_visibility_details": "complete_visibility",
    "EDRPlacements": "edr",
    "confusable_placements": "edr",
    "edr_placements": "edr",
    "non_overlap_target": "edr",
    "overlap_region": "edr",
    "overlap_regions": "edr",
    "recognizable_placements": "edr",
    "Environment": "environment",
    "PlanningError": "errors",
    "SceneError": "errors",
    "VisionError": "errors",
    "VisplanError": "errors",
    "PartialVisibility": "partial_visibility",
    "partial_visibility": "partial_visibility",
    "partial_visibility_details": "partial_visibility",
    "visibility_triangles": "partial_visibility",
    "ViewingPlan": "viewing_plan",
    "plan_viewpoint": "placement",
    "Scenario": "scenario",
    "available_scenarios": "scenario",
    "load_scenario": "scenario",
    "Door": "scene",
    "Obstacle": "scene",
    "Scene": "scene",
    "available_scenes": "scene",
    "load_scene": "scene",
    "scene_from_dict": "scene",
    "PartialBounds": "swept_partial",
    "partial_visibility_bounds": "swept_partial",
    "partial_visibility_bounds_details": "swept_partial",
    "shrink": "uncertainty",
    "ConicArc": "swept_shadow_curves",
    "ExactSweptPartial": "swept_exact",
    "hidden_placements": "swept_exact",
    "sees_throughout": "swept_exact",
    "swept_partial_visibility": "swept_exact",
    "swept_partial_visibility_details": "swept_exact",
    "AimCone": "aim_cone",
    "aim_cone_details": "aim_cone",
    "aim_cone_region": "aim_cone",
    "best_aim": "aim_cone",
    "CriticalPose": "edr_rotating",
    "RotatingEDR": "edr_rotating",
    "critical_poses": "edr_rotating",
    "rotating_edr_placements": "edr_rotating",
    "Detection": "vision",
    "EdgeModel": "edge_model",
    "Match": "vision",
    "bearing_of": "vision",
    "build_model": "edge_model",
    "crop_to_expected": "vision",
    "expected_box": "vision",
    "find_matches": "vision",
    "foreground_mask": "edge_model",
    "group_matches": "vision",
    "intensity_edges": "edge_model",
    "locate": "vision",
    "scale_model": "edge_model",
}

__all__ = [
    "AimCone",
    "CompleteVisibility",
    "ConicArc",
    "CriticalPose",
    "Detection",
    "Door",
    "EDRPlacements",
    "EdgeModel",
    "Environment",
    "ExactSweptPartial",
    "Match",
    "Obstacle",
    "PartialBounds",
    "PartialVisibility",
    "PlanningError",
    "RotatingEDR",
    "Scenario",
    "Scene",
    "SceneError",
    "ViewingPlan",
    "VisionError",
    "VisplanError",
    "__version__",
    "aim_cone_details",
    "aim_cone_region",
    "available_scenarios",
    "available_scenes",
    "bearing_of",
    "best_aim",
    "build_model",
    "complete_visibility",
    "complete_visibility_details",
    "confusable_placements",
    "critical_poses",
    "crop_to_expected",
    "edr_placements",
    "expected_box",
    "find_matches",
    "foreground_mask",
    "group_matches",
    "hidden_placements",
    "intensity_edges",
    "load_scenario",
    "load_scene",
    "locate",
    "non_overlap_target",
    "overlap_region",
    "overlap_regions",
    "partial_visibility",
    "partial_visibility_bounds",
    "partial_visibility_bounds_details",
    "partial_visibility_details",
    "plan_viewpoint",
    "recognizable_placements",
    "rotating_edr_placements",
    "scale_model",
    "scene_from_dict",
    "sees_throughout",
    "shrink",
    "swept_partial_visibility",
    "swept_partial_visibility_details",
    "visibility_triangles",
]


def __getattr__(name: str) -> Any:
    """Import the submodule that defines ``name`` on first use and cache the name here."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'visplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"visplan.{home}"), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_HOMES})


#: Public functions named like the submodule that defines them.
_SHADOWED = frozenset(name for name, home in _HOMES.items() if name == home)


class _Package(types.ModuleType):
    """The package's module type: a function keeps its name when its namesake module loads.

    Importing ``visplan.complete_visibility`` (from anywhere) makes the import system bind the
    submodule as the package attribute ``complete_visibility``, which would hide the function
    of the same name; as with the eager imports this package once made, the function wins.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


if TYPE_CHECKING:  # type checkers and IDEs see the names as ordinary imports
    from visplan.aim_cone import AimCone, aim_cone_details, aim_cone_region, best_aim
    from visplan.complete_visibility import (
        CompleteVisibility,
        complete_visibility,
        complete_visibility_details,
    )
    from visplan.edge_model import (
        EdgeModel,
        build_model,
        foreground_mask,
        intensity_edges,
        scale_model,
    )
    from visplan.edr import (
        EDRPlacements,
        confusable_placements,
        edr_placements,
        non_overlap_target,
        overlap_region,
        overlap_regions,
        recognizable_placements,
    )
    from visplan.edr_rotating import (
        CriticalPose,
        RotatingEDR,
        critical_poses,
        rotating_edr_placements,
    )
    from visplan.environment import Environment
    from visplan.errors import PlanningError, SceneError, VisionError, VisplanError
    from visplan.partial_visibility import (
        PartialVisibility,
        partial_visibility,
        partial_visibility_details,
        visibility_triangles,
    )
    from visplan.placement import plan_viewpoint
    from visplan.scenario import Scenario, available_scenarios, load_scenario
    from visplan.scene import Door, Obstacle, Scene, available_scenes, load_scene, scene_from_dict
    from visplan.swept_exact import (
        ExactSweptPartial,
        hidden_placements,
        sees_throughout,
        swept_partial_visibility,
        swept_partial_visibility_details,
    )
    from visplan.swept_partial import (
        PartialBounds,
        partial_visibility_bounds,
        partial_visibility_bounds_details,
    )
    from visplan.swept_shadow_curves import ConicArc
    from visplan.uncertainty import shrink
    from visplan.viewing_plan import ViewingPlan
    from visplan.vision import (
        Detection,
        Match,
        bearing_of,
        crop_to_expected,
        expected_box,
        find_matches,
        group_matches,
        locate,
    )
