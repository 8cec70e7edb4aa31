"""The ROS 2 graph's fixtures (:mod:`ros_graph`)."""

import pytest
from ros_graph import Graph


@pytest.fixture()
def graph():
    g = Graph()
    yield g
    g.close()
