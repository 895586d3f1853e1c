"""The robot study: participants get a study; robot runs and their test episodes; live sessions get a time budget.

Joins the two heads (the dog study's 0002 and the live sessions' live_0001).

Revision ID: 0003
"""

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = ("0002", "live_0001")
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("participants") as batch:
        batch.add_column(sa.Column("study", sa.String(8), nullable=False, server_default="dog"))
        batch.create_index("ix_participants_study", ["study"])
    with op.batch_alter_table("live_sessions") as batch:
        batch.add_column(sa.Column("limit_step", sa.Integer))
    op.create_table(
        "robot_runs",
        sa.Column("participant_id", sa.String(32), sa.ForeignKey("participants.id", ondelete="CASCADE"),
                  primary_key=True),
        sa.Column("behavior", sa.String(16), nullable=False),
        sa.Column("phase", sa.String(16), nullable=False, index=True),
        sa.Column("practice_step", sa.Integer, nullable=False),
        sa.Column("budget_step", sa.Integer, nullable=False),
        sa.Column("practice_session_id", sa.String(32), sa.ForeignKey("live_sessions.id"), nullable=False),
        sa.Column("training_session_id", sa.String(32), sa.ForeignKey("live_sessions.id")),
        sa.Column("test_episodes", sa.Integer, nullable=False),
        sa.Column("score", sa.Float),
        sa.Column("curve", sa.JSON),
        sa.Column("curve_error", sa.Text),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
    )
    op.create_table(
        "robot_test_episodes",
        sa.Column("participant_id", sa.String(32), sa.ForeignKey("participants.id", ondelete="CASCADE"),
                  primary_key=True),
        sa.Column("k", sa.Integer, primary_key=True),
        sa.Column("success", sa.Boolean, nullable=False),
        sa.Column("seconds", sa.Float, nullable=False),
        sa.Column("frames", sa.JSON, nullable=False),
    )


def downgrade() -> None:
    op.drop_table("robot_test_episodes")
    op.drop_table("robot_runs")
    with op.batch_alter_table("live_sessions") as batch:
        batch.drop_column("limit_step")
    with op.batch_alter_table("participants") as batch:
        batch.drop_index("ix_participants_study")
        batch.drop_column("study")
