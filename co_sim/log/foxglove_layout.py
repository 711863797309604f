"""The Foxglove layout for run logs: one series per thruster of the vehicle, a plan view."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

from co_sim.outputs import json_text

__all__ = ["FOXGLOVE_LAYOUT", "PLAN_3D_PANEL", "PLAN_PLOT_PANEL", "foxglove_layout"]

FOXGLOVE_LAYOUT = Path(__file__).parents[1] / "data" / "foxglove_layout.json"
"""The layout as drawn (for ODIN's eight thrusters): 3D view, reference vs true path,
attitude, thrust, current, psi (one series per thruster in the last three); the plan
view is added to it (:func:`foxglove_layout`)."""

PLAN_3D_PANEL = "3D!plan"
"""The plan view: a 3D panel looking straight down on the world frame (orthographic,
north up), showing the scene (a mission's path and waypoints) and the vehicle."""
PLAN_PLOT_PANEL = "Plot!plan"
"""The vehicle's track in plan: north (``eta[0]``) against east (``eta[1]``), m."""

_PLAN_PANELS = {
    PLAN_3D_PANEL: {
        "followTf": "world",
        "followMode": "follow-none",
        "cameraState": {
            "perspective": False,
            "distance": 60,
            "phi": 0,
            "thetaOffset": 0,
            "target": [0, 0, 0],
            "targetOffset": [0, 0, 0],
            "targetOrientation": [0, 0, 0, 1],
            "fovy": 45,
            "near": 0.5,
            "far": 5000,
        },
        "scene": {"transforms": {"showLabel": False}},
        "topics": {"/odin/scene": {"visible": True}},
        "layers": {
            "grid": {
                "layerId": "foxglove.Grid",
                "visible": True,
                "frameId": "world",
                "size": 100,
                "divisions": 50,
            }
        },
    },
    PLAN_PLOT_PANEL: {
        "title": "plan view: north against east (m)",
        "paths": [
            {
                "value": "/odin/step.eta_true[0]",
                "enabled": True,
                "timestampMethod": "receiveTime",
                "label": "vehicle",
            }
        ],
        "xAxisVal": "custom",
        "xAxisPath": {"value": "/odin/step.eta_true[1]", "enabled": True},
        "showLegend": True,
        "isSynced": False,
    },
}

_PER_THRUSTER_SERIES = re.compile(
    r"^(?P<head>.*\.(?:thrust|thrust_cmd|command|current|current_meas|psi))\[(?P<index>\d+)\]$"
)
"""A plot series of one thruster's field: ``/odin/step.thrust[3]``."""

_LABEL_NUMBER = re.compile(r"\d+$")


def _series_for(paths: list[dict[str, Any]], n_thrusters: int) -> list[dict[str, Any]]:
    """A panel's series with its per-thruster ones redrawn for ``n_thrusters``."""
    template = next((p for p in paths if _PER_THRUSTER_SERIES.match(p.get("value", ""))), None)
    if template is None:
        return paths
    head = _PER_THRUSTER_SERIES.match(template["value"])["head"]
    kept = [p for p in paths if not _PER_THRUSTER_SERIES.match(p.get("value", ""))]
    drawn = []
    for i in range(n_thrusters):
        series = copy.deepcopy(template)
        series["value"] = f"{head}[{i}]"
        if "label" in series:
            series["label"] = _LABEL_NUMBER.sub(str(i + 1), series["label"])
        drawn.append(series)
    return kept + drawn


def _drawn_thrusters() -> int:
    """How many thrusters the layout file draws (its thrust panel's series)."""
    layout = json.loads(FOXGLOVE_LAYOUT.read_text(encoding="utf-8"))
    indices = {
        match["index"]
        for config in layout["configById"].values()
        for series in config.get("paths") or ()
        if isinstance(series, dict)
        and (match := _PER_THRUSTER_SERIES.match(series.get("value", "")))
        and ".thrust[" in series.get("value", "")
    }
    return len(indices)


def _with_plan_view(layout: dict[str, Any]) -> None:
    """Add the plan panels under the layout's first (left) panel, unless it has them."""
    panels = layout["configById"]
    if PLAN_3D_PANEL in panels:
        return
    panels.update(copy.deepcopy(_PLAN_PANELS))
    tree = layout["layout"]
    plan = {"direction": "row", "first": PLAN_3D_PANEL, "second": PLAN_PLOT_PANEL}
    left = tree["first"] if isinstance(tree, dict) else tree
    column = {"direction": "column", "first": left, "second": plan, "splitPercentage": 55}
    if isinstance(tree, dict):
        tree["first"] = column
    else:
        layout["layout"] = column


def foxglove_layout(n_thrusters: int) -> bytes:
    """The layout (JSON bytes) for a vehicle of ``n_thrusters``, with the plan view.

    Every plot panel whose series are per-thruster fields gets one series per
    thruster, labelled ``F1..Fn``, ``I1..In``, ``psi1..psin`` as the file's are;
    the plan panels (:data:`PLAN_3D_PANEL`, :data:`PLAN_PLOT_PANEL`) go under the
    3D view.
    """
    layout = json.loads(FOXGLOVE_LAYOUT.read_text(encoding="utf-8"))
    if n_thrusters != _drawn_thrusters():
        for config in layout["configById"].values():
            if isinstance(config.get("paths"), list):
                config["paths"] = _series_for(config["paths"], n_thrusters)
    _with_plan_view(layout)
    return (json_text(layout, indent=2) + "\n").encode()
