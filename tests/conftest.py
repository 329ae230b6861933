import pytest

from shems_plant.params import defaults


def pytest_itemcollected(item):
    """Mark the tests by kind: ``ros`` (they start real nodes on DDS: every test of the ``ros_env`` fixture,
    and those marked so) and ``fuzz`` (hypothesis tests and the *_fuzz.py files). Under pytest-xdist
    (``--dist loadgroup``, launch_scripts/test.sh) the tests of a module with a module-scoped fixture go to one
    worker together, which computes the fixture once; every other test goes to whichever worker is free, a ROS
    test on a DDS domain of that worker's own slice of SHEMS_TEST_DOMAINS (tests/ros_fixtures.py). (Marked as
    each test is collected: pytest-xdist reads the groups in its pytest_collection_modifyitems.)"""
    if "ros_env" in getattr(item, "fixturenames", ()) or item.get_closest_marker("ros"):
        item.add_marker(pytest.mark.ros)
    if _module_fixtures(item):
        item.add_marker(pytest.mark.xdist_group(item.path.stem))
    if item.path.stem.endswith("_fuzz") or getattr(getattr(item, "obj", None), "is_hypothesis_test", False):
        item.add_marker(pytest.mark.fuzz)


def _module_fixtures(item) -> bool:
    """Whether the test uses a fixture of module (or class or package) scope."""
    info = getattr(item, "_fixtureinfo", None)
    return info is not None and any(
        d.scope in ("module", "class", "package") for defs in info.name2fixturedefs.values() for d in defs
    )


@pytest.fixture(scope="session")
def params():
    """The shipped default parameter set."""
    return defaults()
