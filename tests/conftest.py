import pytest

from shems_plant.params import defaults


@pytest.fixture(scope="session")
def params():
    """The shipped default parameter set."""
    return defaults()
