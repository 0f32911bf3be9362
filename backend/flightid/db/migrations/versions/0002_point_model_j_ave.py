"""point_model.j_ave: the average cost as a column, so that lists of point models never read
their ``data`` (a few hundred kB each). Filled from ``data`` for the rows already there.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-16
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0002'
down_revision = '0001'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table('point_model') as batch:
        batch.add_column(sa.Column('j_ave', sa.Float(), nullable=True))
    point_model = sa.table('point_model', sa.column('j_ave', sa.Float()), sa.column('data', sa.JSON()))
    op.execute(point_model.update().values(j_ave=point_model.c.data['j_ave'].as_float()))


def downgrade() -> None:
    with op.batch_alter_table('point_model') as batch:
        batch.drop_column('j_ave')
