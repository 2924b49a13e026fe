"""Imports go one way: foundation -> geometry/types -> solvers -> flight policy & planners ->
hardware & protocol -> experiments & CLI. A module may import its own layer or lower ones."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "uwbloc"

LAYERS = {
    0: {"_validation", "montecarlo"},  # foundation: argument checks, seeded sweeps
    1: {"waypoints", "cost", "uncertainty", "result", "synthetic", "waypoint_io"},
    2: {
        "_problem",
        "_rbmml",
        "_two_circle",
        "_newton",
        "_scalar",
        "multilateration",
        "grid_search",
    },
    3: {
        "flight_policy",
        "error_bounds",
        "tsp",
        "flight_plan",
        "deployment",
        "static_paths",
        "planner_short",
        "planner_dir",
        "planner_omni",
        "sensor_selection",
        "mission_evaluation",
    },
    4: {
        "dw1000",
        "wakeup_radio",
        "node_energy",
        "node_protocol",
        "radio_channel",
        "drone_model",
        "mission",
        "energy_session",
    },
    5: {
        "experiment_result",
        "paper_experiments",
        "survey_experiments",
        "_plotting",
        "cli",
        "__main__",
        "__init__",
        "_cli_common",
        "_cli_localize",
        "_cli_reproduce",
        "_cli_plan",
        "_cli_mission",
        "_cli_energy",
    },
}
LAYER_OF = {name: level for level, names in LAYERS.items() for name in names}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("uwbloc"):
            parts = node.module.split(".")
            if len(parts) > 1:
                found.add(parts[1])
            else:  # from uwbloc import x
                found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("uwbloc."):
                    found.add(alias.name.split(".")[1])
    return found


def test_every_module_has_a_layer():
    modules = {p.stem for p in SRC.glob("*.py")}
    assert modules == set(LAYER_OF), modules ^ set(LAYER_OF)


@pytest.mark.parametrize("module", sorted(LAYER_OF))
def test_no_module_imports_a_higher_layer(module):
    level = LAYER_OF[module]
    for imported in _imports(SRC / f"{module}.py"):
        assert LAYER_OF[imported] <= level, f"{module} (layer {level}) imports {imported}"
