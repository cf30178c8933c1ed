"""visplan: visibility-based planning of sensor control strategies.

An implementation of Briggs & Donald, "Visibility-Based Planning of Sensor Control Strategies"
(Algorithmica 26, 2000): where a sensor can stand so that a polygonal target is completely or
partially visible, with sensor position and aim uncertainty, and the EDR placements from which
goal and failure are recognizable and never confused.

Units are metres and radians in a world frame with x right, y up (see DESIGN.md).
"""

from visplan.complete_visibility import (
    CompleteVisibility,
    complete_visibility,
    complete_visibility_details,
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
from visplan.environment import Environment
from visplan.errors import PlanningError, SceneError, VisionError, VisplanError
from visplan.partial_visibility import (
    PartialVisibility,
    partial_visibility,
    partial_visibility_details,
    visibility_triangles,
)
from visplan.placement import ViewingPlan, plan_viewpoint
from visplan.scenario import Scenario, available_scenarios, load_scenario
from visplan.scene import Door, Obstacle, Scene, available_scenes, load_scene, scene_from_dict
from visplan.swept_partial import (
    PartialBounds,
    partial_visibility_bounds,
    partial_visibility_bounds_details,
)
from visplan.uncertainty import shrink
from visplan.vision import (
    Detection,
    EdgeModel,
    Match,
    bearing_of,
    build_model,
    crop_to_expected,
    expected_box,
    find_matches,
    foreground_mask,
    group_matches,
    intensity_edges,
    locate,
    scale_model,
)

__version__ = "0.1.0"

__all__ = [
    "CompleteVisibility",
    "Detection",
    "Door",
    "EDRPlacements",
    "EdgeModel",
    "Environment",
    "Match",
    "Obstacle",
    "PartialBounds",
    "PartialVisibility",
    "PlanningError",
    "Scenario",
    "Scene",
    "SceneError",
    "ViewingPlan",
    "VisionError",
    "VisplanError",
    "__version__",
    "available_scenarios",
    "available_scenes",
    "bearing_of",
    "build_model",
    "complete_visibility",
    "complete_visibility_details",
    "confusable_placements",
    "crop_to_expected",
    "edr_placements",
    "expected_box",
    "find_matches",
    "foreground_mask",
    "group_matches",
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
    "scale_model",
    "scene_from_dict",
    "shrink",
    "visibility_triangles",
]
