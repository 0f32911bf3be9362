"""The Alembic migrations build exactly the tables of flightid.db.models (on SQLite and on
PostgreSQL, where the JSON columns are JSONB), and 0002 fills point_model.j_ave for rows written
before it."""

from __future__ import annotations

from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import text

from flightid.db.models import Base
from flightid.db.session import alembic_config, make_engine, upgrade


def test_migrations_match_the_models(tmp_path, database_url):
    engine = make_engine(database_url or f"sqlite:///{tmp_path / 'f.db'}")
    upgrade(engine)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
        json_types = {t for (t,) in conn.execute(text(
            "SELECT DISTINCT data_type FROM information_schema.columns WHERE table_schema = current_schema() "
            "AND column_name IN ('data', 'params', 'files', 'response')"))} if engine.dialect.name == "postgresql" else None
    engine.dispose()
    print(diff)
    assert diff == []
    assert json_types in (None, {"jsonb"})


def test_0002_fills_j_ave_from_the_stored_data(tmp_path):
    url = f"sqlite:///{tmp_path / 'f.db'}"
    engine = make_engine(url)
    cfg = alembic_config(url)
    with engine.begin() as conn:
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, "0001")
    with engine.begin() as conn:
        conn.execute(text("INSERT INTO campaign (id, name, created_at, files, summary) VALUES (1, 'c', '2026-01-01', '{}', '{}')"))
        for i, data in enumerate(['{"j_ave": 12.5}', '{"j_ave": null}', '{}'], start=1):
            conn.execute(text("INSERT INTO point_model (id, campaign_id, test_point, loading, axis, version, data, status, "
                              "etag, created_at) VALUES (:i, 1, 'TP3', 'heavy', :axis, 1, :d, 'provisional', '', '2026-01-01')"),
                         {"i": i, "axis": f"a{i}", "d": data})
    upgrade(engine)
    with engine.connect() as conn:
        rows = conn.execute(text("SELECT id, j_ave FROM point_model ORDER BY id")).all()
    engine.dispose()
    assert [tuple(r) for r in rows] == [(1, 12.5), (2, None), (3, None)]
