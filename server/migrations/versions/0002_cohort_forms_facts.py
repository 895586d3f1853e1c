"""Participants' cohort, comprehension and questionnaire answers, room for the study's facts.

Revision ID: 0002
"""

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("participants") as batch:
        batch.add_column(sa.Column("cohort", sa.String(16), nullable=False, server_default="live"))
        batch.create_index("ix_participants_cohort", ["cohort"])
    with op.batch_alter_table("study_meta") as batch:
        batch.alter_column("value", type_=sa.Text, existing_type=sa.String(256), existing_nullable=False)
    op.create_table(
        "form_answers",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("participant_id", sa.String(32), sa.ForeignKey("participants.id", ondelete="CASCADE"),
                  nullable=False, index=True),
        sa.Column("form", sa.String(16), nullable=False),
        sa.Column("attempt", sa.Integer, nullable=False),
        sa.Column("item", sa.String(64), nullable=False),
        sa.Column("answer", sa.Text, nullable=False),
        sa.Column("correct", sa.Boolean),
        sa.Column("answered_at", sa.DateTime(timezone=True), nullable=False),
        sa.UniqueConstraint("participant_id", "form", "attempt", "item", name="uq_form_answers_item"),
    )


def downgrade() -> None:
    op.drop_table("form_answers")
    with op.batch_alter_table("study_meta") as batch:
        batch.alter_column("value", type_=sa.String(256), existing_type=sa.Text, existing_nullable=False)
    with op.batch_alter_table("participants") as batch:
        batch.drop_index("ix_participants_cohort")
        batch.drop_column("cohort")
