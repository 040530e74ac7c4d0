"""The two tiers of the suite: a test module that imports rclpy or ROS message packages at its top level is
of the ROS tier and must say so (`pytestmark = pytest.mark.ros`), or `./spfp test --fast` would run it."""

from __future__ import annotations

import ast
from pathlib import Path

ROS_PACKAGES = ("rclpy", "rcl_interfaces", "std_msgs", "nav_msgs", "sensor_msgs", "builtin_interfaces", "spfp_msgs")


def _imports(tree: ast.Module) -> set[str]:
    out = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module.split(".")[0])
    return out


def _marked_ros(tree: ast.Module) -> bool:
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets):
            return "pytest.mark.ros" in ast.unparse(node.value)
    return False


def test_every_module_that_imports_ros_is_in_the_ros_tier():
    unmarked = []
    for path in sorted(Path(__file__).parent.glob("test_*.py")):
        tree = ast.parse(path.read_text())
        if _imports(tree) & set(ROS_PACKAGES) and not _marked_ros(tree):
            unmarked.append(path.name)
    assert unmarked == []


def test_the_rule_sees_an_import_and_a_mark():
    tree = ast.parse("import pytest\nfrom rclpy.node import Node\n")
    assert _imports(tree) & set(ROS_PACKAGES) and not _marked_ros(tree)
    assert _marked_ros(ast.parse("import pytest\npytestmark = [pytest.mark.ros, pytest.mark.skipif(True)]\n"))
