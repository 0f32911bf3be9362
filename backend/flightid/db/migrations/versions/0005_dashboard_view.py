"""dashboard_view: the dashboard views a worker computes when a job of the campaign finishes
(the first request after a job is served from them, not built on demand). A cache:
downgrading drops it, and a database without it builds views on request as before.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-21
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0005'
down_revision = '0004'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        'dashboard_view',
        sa.Column('key', sa.String(length=64), nullable=False),
        sa.Column('campaign_id', sa.Integer(), nullable=False),
        sa.Column('name', sa.String(length=50), nullable=False),
        sa.Column('body', sa.LargeBinary(), nullable=False),
        sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(['campaign_id'], ['campaign.id'], ondelete='CASCADE'),
        sa.PrimaryKeyConstraint('key'),
    )
    with op.batch_alter_table('dashboard_view') as batch:
        batch.create_index(batch.f('ix_dashboard_view_campaign_id'), ['campaign_id'], unique=False)


def downgrade() -> None:
    with op.batch_alter_table('dashboard_view') as batch:
        batch.drop_index(batch.f('ix_dashboard_view_campaign_id'))
    op.drop_table('dashboard_view')
