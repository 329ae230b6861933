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


#: The layer rule: each package and the packages it may import (dependencies point down). The contract
#: (shems_msgs_py) imports none; the plant's core and the recorder only the contract; the controller also the
#: plant's shipped parameters (its node's default damping range); analysis reads logs and, for the spectral
#: prediction and the run_info envelopes, the plant's model and checks; the batch runner and the studies
#: compose the cores.
LAYERS = {
    "shems_msgs_py": set(),
    "shems_plant": {"shems_msgs_py"},
    "shems_recorder": {"shems_msgs_py"},
    "shems_foxglove": {"shems_msgs_py"},
    "shems_controller": {"shems_msgs_py", "shems_plant"},
    "shems_analysis": {"shems_msgs_py", "shems_plant", "shems_controller"},
    "shems_sim": {"shems_msgs_py", "shems_plant", "shems_controller"},
    "shems_study": {"shems_msgs_py", "shems_plant", "shems_controller", "shems_analysis", "shems_sim"},
}
ROS_MODULES = ("rclpy", "rcl_interfaces", "std_msgs", "rosgraph_msgs", "builtin_interfaces")


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path``, at module level or inside a function;
    ``from . import x`` gives the submodule ``x`` where it is one."""
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[: len(package) - node.level + 1]) if node.level else ""
            target = ".".join(filter(None, (base, node.module)))
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                is_module = (ROOT / Path(*sub.split("."))).with_suffix(".py").is_file() or (
                    ROOT / Path(*sub.split(".")) / "__init__.py"
                ).is_file()
                out.append((node.lineno, sub if is_module else target))
    return out


def sources() -> list[Path]:
    return [path for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))]


def test_the_layer_table_covers_every_package():
    assert set(LAYERS) == set(PACKAGES)


def test_dependencies_point_down():
    """The layer rule, with no exception: every import of a shems package (at module level or inside a
    function) is one LAYERS allows."""
    offenders = []
    for path in sources():
        package = module_name(path).split(".")[0]
        for line, name in imports(path):
            top = name.split(".")[0]
            if top in LAYERS and top != package and top not in LAYERS[package]:
                offenders.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not offenders


def test_rclpy_only_in_the_ros_shell():
    """ROS imports only in the node modules (shems_msgs_py/node.py and */node.py)."""
    offenders = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in sources()
        for line, name in imports(path)
        if name.split(".")[0] in ROS_MODULES and path.name != "node.py"
    ]
    assert not offenders


def test_no_import_circle_within_a_package():
    """The modules of each package import each other without a circle (function-level imports counted:
    they hide a circle, they do not remove it)."""
    graph = {module_name(path): set() for path in sources()}
    for path in sources():
        here = module_name(path)
        graph[here] |= {name for _, name in imports(path) if name in graph and name != here}
    done: set[str] = set()

    def visit(node: str, trail: list[str]) -> None:
        if node in trail:
            raise AssertionError("import circle: " + " -> ".join(trail[trail.index(node) :] + [node]))
        if node in done:
            return
        for target in sorted(graph[node]):
            visit(target, trail + [node])
        done.add(node)

    for node in sorted(graph):
        visit(node, [])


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
