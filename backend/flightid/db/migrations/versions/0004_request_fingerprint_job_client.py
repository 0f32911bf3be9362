"""idempotency.fingerprint (an Idempotency-Key is bound to its request's content) and
job.client (who queued a job, for the per-client limit on active jobs). Both nullable: rows
written before have neither and are not checked.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-21
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0004'
down_revision = '0003'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table('idempotency') as batch:
        batch.add_column(sa.Column('fingerprint', sa.String(length=64), nullable=True))
    with op.batch_alter_table('job') as batch:
        batch.add_column(sa.Column('client', sa.String(length=200), nullable=True))
        batch.create_index(batch.f('ix_job_client'), ['client'], unique=False)


def downgrade() -> None:
    with op.batch_alter_table('job') as batch:
        batch.drop_index(batch.f('ix_job_client'))
        batch.drop_column('client')
    with op.batch_alter_table('idempotency') as batch:
        batch.drop_column('fingerprint')
