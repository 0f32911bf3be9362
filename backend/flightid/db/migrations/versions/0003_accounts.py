"""Accounts: users with roles, hashed API tokens, browser sessions; ``job.created_by`` (who
started a job, for the self-approval rule) and ``review.reviewer_id`` (the authenticated user).

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-20
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0003'
down_revision = '0002'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table('user_account',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=100), nullable=False),
    sa.Column('role', sa.String(length=20), nullable=False),
    sa.Column('password_hash', sa.String(length=500), nullable=True),
    sa.Column('active', sa.Boolean(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('name')
    )
    op.create_table('api_token',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('user_id', sa.Integer(), nullable=False),
    sa.Column('token_sha256', sa.String(length=64), nullable=False),
    sa.Column('label', sa.String(length=200), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('revoked_at', sa.DateTime(timezone=True), nullable=True),
    sa.ForeignKeyConstraint(['user_id'], ['user_account.id'], ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('token_sha256')
    )
    with op.batch_alter_table('api_token') as batch:
        batch.create_index(batch.f('ix_api_token_user_id'), ['user_id'], unique=False)
    op.create_table('auth_session',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('user_id', sa.Integer(), nullable=False),
    sa.Column('token_sha256', sa.String(length=64), nullable=False),
    sa.Column('csrf_token', sa.String(length=100), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('expires_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['user_id'], ['user_account.id'], ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('token_sha256')
    )
    with op.batch_alter_table('auth_session') as batch:
        batch.create_index(batch.f('ix_auth_session_user_id'), ['user_id'], unique=False)
    with op.batch_alter_table('job') as batch:
        batch.add_column(sa.Column('created_by', sa.Integer(), nullable=True))
        batch.create_foreign_key('fk_job_created_by', 'user_account', ['created_by'], ['id'], ondelete='SET NULL')
    with op.batch_alter_table('review') as batch:
        batch.add_column(sa.Column('reviewer_id', sa.Integer(), nullable=True))
        batch.create_foreign_key('fk_review_reviewer_id', 'user_account', ['reviewer_id'], ['id'], ondelete='SET NULL')


def downgrade() -> None:
    with op.batch_alter_table('review') as batch:
        batch.drop_constraint('fk_review_reviewer_id', type_='foreignkey')
        batch.drop_column('reviewer_id')
    with op.batch_alter_table('job') as batch:
        batch.drop_constraint('fk_job_created_by', type_='foreignkey')
        batch.drop_column('created_by')
    op.drop_table('auth_session')
    op.drop_table('api_token')
    op.drop_table('user_account')
