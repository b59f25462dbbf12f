from __future__ import annotations

from pathlib import Path

from vrdagger.settings import ENV_VARS, Settings


def test_embedded_defaults(tmp_path: Path):
    settings = Settings(data_dir=tmp_path / "var" / "data")
    assert settings.resolved_database_url == f"sqlite:///{tmp_path / 'var' / 'vrdagger.db'}"
    assert settings.broker_url == f"sqla+sqlite:///{tmp_path / 'var' / 'celery-broker.db'}"
    assert (settings.database_kind, settings.broker_kind) == ("sqlite", "sqla+sqlite")


def test_environment_switches_to_redis_and_postgres(monkeypatch):
    monkeypatch.setenv("DATABASE_URL", "postgresql+psycopg://u@db:5432/vrdagger")
    monkeypatch.setenv("REDIS_URL", "redis://redis:6379/0")
    monkeypatch.setenv("PORT", "9001")
    settings = Settings()
    assert (settings.database_kind, settings.broker_kind, settings.port) == ("postgresql", "redis", 9001)
    assert settings.broker_url == settings.result_backend == "redis://redis:6379/0"


def test_env_var_names():
    assert {"DATABASE_URL", "REDIS_URL", "DATA_DIR", "SECRET_KEY", "HOST", "PORT"} <= set(ENV_VARS)
