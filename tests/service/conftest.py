import pytest
from fastapi.testclient import TestClient

from service.config import Settings
from service.main import create_app


def make_client(**overrides):
    settings = Settings(**{"workers": 1, "queue_size": 8, **overrides})
    return TestClient(create_app(settings).state.asgi)


@pytest.fixture(scope="module")
def client():
    with make_client() as c:
        yield c
