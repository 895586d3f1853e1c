"""Live training sessions: sessions, events, action log, checkpoints.

A branch of its own off 0001 (server.core.migrate upgrades every head), so it merges with
the dog study's migrations in any order.

Revision ID: live_0001
"""

import sqlalchemy as sa
from alembic import op

revision = "live_0001"
down_revision = "0001"
branch_labels = ("live",)
depends_on = None


def upgrade() -> None:
    op.create_table(
        "live_sessions",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("token_hash", sa.String(64), nullable=False, unique=True),
        sa.Column("algorithm", sa.String(16), nullable=False),
        sa.Column("seed", sa.Integer, nullable=False),
        sa.Column("label", sa.String(128)),
        sa.Column("agent_config", sa.JSON, nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("step", sa.Integer, nullable=False),
        sa.Column("t", sa.Float, nullable=False),
        sa.Column("paused", sa.Boolean, nullable=False),
        sa.Column("mode", sa.String(8), nullable=False),
        sa.Column("n_plus1", sa.Integer, nullable=False),
        sa.Column("n_plus4", sa.Integer, nullable=False),
        sa.Column("n_minus1", sa.Integer, nullable=False),
        sa.Column("n_events", sa.Integer, nullable=False),
        sa.Column("lease_owner", sa.String(96)),
        sa.Column("lease_until", sa.DateTime(timezone=True)),
    )
    op.create_table(
        "live_events",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("session_id", sa.String(32), sa.ForeignKey("live_sessions.id", ondelete="CASCADE"), nullable=False, index=True),
        sa.Column("seq", sa.Integer, nullable=False),
        sa.Column("step", sa.Integer, nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("value", sa.Float),
        sa.Column("x", sa.Float),
        sa.Column("y", sa.Float),
        sa.Column("heading", sa.Float),
        sa.Column("mode", sa.String(8)),
        sa.Column("credited_step", sa.Integer),
        sa.Column("trace", sa.Float),
        sa.Column("probs", sa.JSON),
        sa.Column("shares", sa.JSON),
        sa.Column("received_at", sa.DateTime(timezone=True), nullable=False),
        sa.UniqueConstraint("session_id", "seq", name="uq_live_events_seq"),
    )
    op.create_table(
        "live_actions",
        sa.Column("session_id", sa.String(32), sa.ForeignKey("live_sessions.id", ondelete="CASCADE"), primary_key=True),
        sa.Column("first_step", sa.Integer, primary_key=True),
        sa.Column("actions", sa.Text, nullable=False),
    )
    op.create_table(
        "live_checkpoints",
        sa.Column("session_id", sa.String(32), sa.ForeignKey("live_sessions.id", ondelete="CASCADE"), primary_key=True),
        sa.Column("step", sa.Integer, nullable=False),
        sa.Column("seq", sa.Integer, nullable=False),
        sa.Column("data", sa.LargeBinary, nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
    )


def downgrade() -> None:
    op.drop_table("live_checkpoints")
    op.drop_table("live_actions")
    op.drop_table("live_events")
    op.drop_table("live_sessions")
