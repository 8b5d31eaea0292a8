"""Shared fixtures: the aircraft data and models, built once per session."""

import pytest

from mfv_jsb.vehicle import aero
from mfv_jsb.vehicle.model import ReducedModel


@pytest.fixture(scope="session")
def aero_data():
    return aero.load_aircraft()


@pytest.fixture(scope="session")
def paper_model(aero_data):
    return ReducedModel(aero_data)


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``-n``, the README's test command): the tests of a module that share
    a module-scoped fixture run in one worker (``--dist loadgroup``), so its flights are flown
    once, not once per worker; every other test goes to whichever worker is free."""
    for item in items:
        defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
        if any(d and d[-1].scope == "module" for d in defs.values()):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
