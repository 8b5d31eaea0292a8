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
