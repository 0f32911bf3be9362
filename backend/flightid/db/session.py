"""Engine, sessions and migrations. One engine per process (workers build their own).

SQLite rules (engineering notes, "SQLite under concurrent writers"): the driver's own transaction
handling is switched off (``isolation_level = None``) and every write transaction starts with
``BEGIN IMMEDIATE``; read-only sessions (:func:`read_session`) start a deferred ``BEGIN`` so that
readers never wait for the write lock in WAL mode. A writer waits up to the busy timeout for the
lock held by another connection or process, then fails with "database is locked" (:func:`is_busy`),
which the API answers with 503 and ``Retry-After`` and the workers retry.

PostgreSQL (``postgresql+psycopg://...``) locks rows, not the database: writers of different rows
never wait for each other. A write that waits for a row lock longer than the busy timeout
(``lock_timeout``) fails with ``lock_not_available``, which :func:`is_busy` counts as busy too.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine, create_engine, event
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import Session, sessionmaker

MIGRATIONS_DIR = Path(__file__).with_name("migrations")
READONLY = "flightid_readonly"
BUSY_TIMEOUT_S = 5.0
BUSY_MESSAGES = ("database is locked", "database is busy", "database table is locked")
MIGRATION_LOCK = 0x666C6964  # PostgreSQL advisory lock key of the migrations ("flid")
BUSY_SQLSTATES = ("55P03",)  # PostgreSQL lock_not_available (lock_timeout)


def is_busy(err: BaseException) -> bool:
    """True for the error of a write that waited the whole busy timeout for another writer."""
    if not isinstance(err, OperationalError):
        return False
    return getattr(err.orig, "sqlstate", None) in BUSY_SQLSTATES or any(m in str(err.orig) for m in BUSY_MESSAGES)


def make_engine(url: str, busy_timeout_s: float = BUSY_TIMEOUT_S) -> Engine:
    """An engine for ``url``; for SQLite, WAL mode, foreign keys, ``BEGIN IMMEDIATE`` and a write
    that waits at most ``busy_timeout_s`` for the lock; for PostgreSQL, a row lock waited for at
    most ``busy_timeout_s``."""
    busy_ms = int(busy_timeout_s * 1000)
    if not url.startswith("sqlite"):
        engine = create_engine(url, pool_pre_ping=True)
        if engine.dialect.name == "postgresql":
            @event.listens_for(engine, "connect")
            def _connect_pg(dbapi_conn, _record) -> None:
                with dbapi_conn.cursor() as cur:
                    cur.execute(f"SET SESSION lock_timeout = {busy_ms}")
                dbapi_conn.commit()
        return engine
    engine = create_engine(url, connect_args={"check_same_thread": False, "timeout": busy_timeout_s})

    @event.listens_for(engine, "connect")
    def _connect(dbapi_conn, _record) -> None:
        dbapi_conn.isolation_level = None  # we emit BEGIN ourselves
        cur = dbapi_conn.cursor()
        if cur.execute("PRAGMA journal_mode").fetchone()[0].lower() != "wal":
            cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA foreign_keys=ON")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.execute(f"PRAGMA busy_timeout={busy_ms}")
        cur.close()

    @event.listens_for(engine, "begin")
    def _begin(conn) -> None:
        readonly = conn.get_execution_options().get(READONLY, False)
        conn.exec_driver_sql("BEGIN" if readonly else "BEGIN IMMEDIATE")

    return engine


def make_sessionmaker(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(engine, expire_on_commit=False)


@contextmanager
def read_session(factory: sessionmaker[Session]) -> Iterator[Session]:
    """A session for reads only: deferred BEGIN on SQLite, never commits."""
    engine = factory.kw["bind"]
    with Session(engine.execution_options(**{READONLY: True}), expire_on_commit=False) as session:
        yield session


def alembic_config(url: str) -> Config:
    """The Alembic configuration built in code (``alembic.ini`` beside the migrations is for the
    ``alembic`` command line only)."""
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS_DIR))
    cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    return cfg


def upgrade(engine: Engine) -> None:
    """Bring the database schema to the newest revision (``alembic upgrade head``). On
    PostgreSQL, services starting together on one database take turns (an advisory lock held to
    the end of the migration's transaction)."""
    cfg = alembic_config(engine.url.render_as_string(hide_password=False))
    with engine.begin() as conn:
        if engine.dialect.name == "postgresql":
            conn.exec_driver_sql(f"SELECT pg_advisory_xact_lock({MIGRATION_LOCK})")
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, "head")
