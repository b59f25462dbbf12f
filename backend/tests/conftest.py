from __future__ import annotations

from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from vrdagger.api.app import create_app
from vrdagger.settings import Settings
from vrdagger.testing.services import postgres_server, redis_server


@pytest.fixture
def settings(tmp_path: Path) -> Settings:
    return Settings(data_dir=tmp_path / "var" / "data", frontend_dist=tmp_path / "no-frontend")


@pytest.fixture
def client(settings: Settings):
    with TestClient(create_app(settings)) as test_client:
        yield test_client


@pytest.fixture(scope="session")
def redis_url():
    with redis_server() as url:
        yield url


@pytest.fixture(scope="session")
def postgres_url():
    with postgres_server() as url:
        yield url
