"""Participants, responses and the per-database export salt.

Revision ID: 0001
"""

import secrets

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "participants",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("token_hash", sa.String(64), nullable=False, unique=True),
        sa.Column("platform", sa.String(16), nullable=False),
        sa.Column("worker_id", sa.String(128)),
        sa.Column("assignment_id", sa.String(128)),
        sa.Column("hit_id", sa.String(128)),
        sa.Column("study_id", sa.String(128)),
        sa.Column("session_id", sa.String(128)),
        sa.Column("condition", sa.String(32), nullable=False, index=True),
        sa.Column("prior_label", sa.String(32), nullable=False),
        sa.Column("status", sa.String(16), nullable=False, index=True),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("completed_at", sa.DateTime(timezone=True)),
        sa.Column("completion_code", sa.String(16), nullable=False),
        sa.Column("n_responses", sa.Integer, nullable=False),
        sa.Column("shown_index", sa.Integer),
        sa.Column("shown_at", sa.DateTime(timezone=True)),
        sa.UniqueConstraint("platform", "worker_id", name="uq_participants_platform_worker"),
    )
    op.create_table(
        "responses",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("participant_id", sa.String(32), sa.ForeignKey("participants.id", ondelete="CASCADE"), nullable=False, index=True),
        sa.Column("trial_index", sa.Integer, nullable=False),
        sa.Column("condition", sa.String(32), nullable=False),
        sa.Column("phase", sa.String(16), nullable=False),
        sa.Column("episode", sa.Integer, nullable=False),
        sa.Column("step", sa.Integer, nullable=False),
        sa.Column("state", sa.JSON, nullable=False),
        sa.Column("action", sa.String(16), nullable=False),
        sa.Column("next_state", sa.JSON, nullable=False),
        sa.Column("value", sa.Float, nullable=False),
        sa.Column("touched", sa.Boolean, nullable=False),
        sa.Column("shown_at", sa.DateTime(timezone=True)),
        sa.Column("answered_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("client_ms", sa.Float),
        sa.UniqueConstraint("participant_id", "episode", "step", name="uq_responses_trial"),
    )
    meta = op.create_table(
        "study_meta",
        sa.Column("key", sa.String(64), primary_key=True),
        sa.Column("value", sa.String(256), nullable=False),
    )
    op.bulk_insert(meta, [{"key": "export_salt", "value": secrets.token_hex(16)}])


def downgrade() -> None:
    op.drop_table("study_meta")
    op.drop_table("responses")
    op.drop_table("participants")
