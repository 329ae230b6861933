"""docs/architecture.md is true to the code: topics, console scripts, built-in laws and their settings,
the layer rule; nothing in the repository points outside it."""

import ast
import re
import subprocess
from pathlib import Path

import pytest
import tomllib

from shems_controller.laws import BUILTIN_LAWS
from shems_msgs_py.contract import TOPICS

ROOT = Path(__file__).resolve().parent.parent
DOC = (ROOT / "docs" / "architecture.md").read_text()
#: the top-level import packages (their subpackages are listed too, for setuptools)
SETUPTOOLS_PACKAGES = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
PACKAGES = [name for name in SETUPTOOLS_PACKAGES if "." not in name]


@pytest.mark.parametrize("topic", sorted(TOPICS))
def test_every_topic_is_in_the_contract_table(topic):
    row = re.search(rf"^\| `{re.escape(topic)}` \| ([^|]+) \|", DOC, re.MULTILINE)
    assert row, f"{topic} has no row in the contract table of docs/architecture.md"
    assert row.group(1).strip().split()[0] == TOPICS[topic][0].replace("/msg/", "/")


def test_every_console_script_is_documented():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    missing = [name for name in scripts if not re.search(rf"^\| `{name}` \|", DOC, re.MULTILINE)]
    assert not missing, f"console scripts without a row in docs/architecture.md: {missing}"


def test_every_package_is_documented():
    missing = [name for name in PACKAGES if f"| `{name}/` |" not in DOC]
    assert not missing


@pytest.mark.parametrize("law", sorted(BUILTIN_LAWS))
def test_every_builtin_law_and_setting_is_documented(law):
    row = next((line for line in DOC.splitlines() if line.startswith("| `") and f"`{law}`" in line.split("|")[1]), None)
    assert row, f"law {law} has no row in the law table"
    for setting in BUILTIN_LAWS[law].SETTINGS:
        assert f"`{setting.name}`" in row, f"{law}: setting {setting.name} missing from its row"


def test_rclpy_only_in_the_ros_shell():
    """The layer rule as the document states it: ROS imports only in shems_msgs_py/node.py and */node.py."""
    ros_modules = ("rclpy", "rcl_interfaces", "std_msgs", "rosgraph_msgs", "builtin_interfaces")
    offenders = []
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            tree = ast.parse(path.read_text())
            for node in ast.walk(tree):
                names = (
                    [a.name for a in node.names]
                    if isinstance(node, ast.Import)
                    else [node.module or ""]
                    if isinstance(node, ast.ImportFrom)
                    else []
                )
                if any(n.split(".")[0] in ros_modules for n in names) and path.name != "node.py":
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders


def test_nothing_points_outside_the_repository():
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    outside = re.compile(r"\.\./shared|/work/|shared brief")
    # .ci/ is the CI machinery: CI lays a copy of shared/ beside the clone and takes tools from it if present
    hits = [
        name
        for name in tracked
        if name != "tests/test_docs.py"
        and not name.startswith(".ci/")
        and (ROOT / name).is_file()
        and outside.search((ROOT / name).read_text(errors="ignore"))
    ]
    assert not hits, f"files pointing outside the repository: {hits}"


@pytest.mark.parametrize("page", ["nodes.md", "bad-input.md", "studies.md", "deployment.md"])
def test_reference_pages_are_linked_from_the_readme_and_the_architecture(page):
    assert (ROOT / "docs" / page).is_file()
    assert f"](docs/{page})" in (ROOT / "README.md").read_text()
    assert f"{page}" in DOC


def test_every_plant_node_parameter_is_in_the_nodes_table():
    """docs/nodes.md's table of the plant node's own parameters: one row per NODE_PARAMETERS entry, with its
    default (read from the source, so no rclpy is needed)."""
    tree = ast.parse((ROOT / "shems_plant" / "node.py").read_text())
    table = next(
        node.value
        for node in tree.body
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", "") == "NODE_PARAMETERS"
    )
    assert isinstance(table, ast.Dict)
    page = (ROOT / "docs" / "nodes.md").read_text()
    for key, value in zip(table.keys, table.values):
        name, default = ast.literal_eval(key), ast.literal_eval(value)[0]
        shown = (
            str(default).lower()
            if isinstance(default, bool)
            else f"`{default}`"
            if isinstance(default, str)
            else str(default)
        )
        assert re.search(rf"^ *\| `{name}` \| {re.escape(shown)} \|", page, re.MULTILINE), (
            f"{name} ({shown}) not in docs/nodes.md"
        )
