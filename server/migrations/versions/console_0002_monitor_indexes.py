"""Indexes for the console's monitor (server/console/monitor.py, tests/bench/bench_monitor.py).

- participants (study, status, cohort, condition, started_at): a study's counts per cohort and
  condition read from the index alone, and its unfinished participants found as one range
  (study, "active") instead of every participant of the study read and filtered.
- form_answers (form) WHERE correct = false: the wrong check answers, newest first, without a
  walk over every answer of the study (partial: the right answers and the questionnaire's are not
  in it).

Revision ID: console_0002
"""

import sqlalchemy as sa
from alembic import op

revision = "console_0002"
down_revision = "console_0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_index("ix_participants_study_status", "participants",
                    ["study", "status", "cohort", "condition", "started_at"])
    op.create_index("ix_form_answers_wrong", "form_answers", ["form"],
                    sqlite_where=sa.text("correct = 0"), postgresql_where=sa.text("correct = false"))


def downgrade() -> None:
    op.drop_index("ix_form_answers_wrong", "form_answers")
    op.drop_index("ix_participants_study_status", "participants")
