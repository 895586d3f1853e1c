"""Studies: a row per study (slug, kind, title, protocol, status), and every participant belongs to one.

The two default studies, `dog` and `robot`, are made from what the database holds: the dog
study's stored facts (study_meta "study") and, for both, the participants already there,
whose `study` ("dog" or "robot") is already the default study's slug. Their protocol is
left empty: `coachlab serve --protocol / --robot-protocol` fills it in (and checks the
dog's facts) at its next start. Today's rule, one participation per worker across both,
becomes the two studies excluding each other; the database now refuses a worker twice
within one study rather than across the whole table.

Revision ID: 0004
"""

import json
from datetime import UTC, datetime

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "live_0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    studies = op.create_table(
        "studies",
        sa.Column("slug", sa.String(64), primary_key=True),
        sa.Column("kind", sa.String(8), nullable=False),
        sa.Column("title", sa.Text, nullable=False, server_default=""),
        sa.Column("protocol", sa.JSON),
        sa.Column("facts", sa.JSON),
        sa.Column("status", sa.String(8), nullable=False, server_default="draft"),
        sa.Column("exclude_studies", sa.JSON, nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("opened_at", sa.DateTime(timezone=True)),
        sa.Column("closed_at", sa.DateTime(timezone=True)),
    )
    connection = op.get_bind()
    stored = connection.execute(sa.text("SELECT value FROM study_meta WHERE key = 'study'")).scalar()
    now = datetime.now(UTC)
    if connection.dialect.name == "sqlite":
        now = now.replace(tzinfo=None)  # as server.core.db.UTCDateTime stores it
    first = dict(connection.execute(sa.text("SELECT study, MIN(started_at) FROM participants GROUP BY study")).all())
    op.bulk_insert(studies, [
        {"slug": "dog", "kind": "dog", "title": "The dog study", "protocol": None,
         "facts": json.loads(stored) if stored else None, "status": "open", "exclude_studies": ["robot"],
         "created_at": now, "opened_at": _time(first.get("dog")) or now, "closed_at": None},
        {"slug": "robot", "kind": "robot", "title": "The robot study", "protocol": None, "facts": None,
         "status": "open", "exclude_studies": ["dog"], "created_at": now,
         "opened_at": _time(first.get("robot")) or now, "closed_at": None},
    ])
    with op.batch_alter_table("participants") as batch:
        batch.alter_column("study", type_=sa.String(64), existing_type=sa.String(8), existing_nullable=False,
                           server_default=None)
        batch.create_foreign_key("fk_participants_study", "studies", ["study"], ["slug"])
        batch.drop_constraint("uq_participants_platform_worker", type_="unique")
        batch.create_unique_constraint("uq_participants_study_platform_worker", ["study", "platform", "worker_id"])


def _time(value):
    """MIN(started_at) as the backend hands it back: a datetime, or SQLite's text."""
    if value is None or isinstance(value, datetime):
        return value
    return datetime.fromisoformat(value)


def downgrade() -> None:
    with op.batch_alter_table("participants") as batch:
        batch.drop_constraint("uq_participants_study_platform_worker", type_="unique")
        batch.create_unique_constraint("uq_participants_platform_worker", ["platform", "worker_id"])
        batch.drop_constraint("fk_participants_study", type_="foreignkey")
        batch.alter_column("study", type_=sa.String(8), existing_type=sa.String(64), existing_nullable=False,
                           server_default="dog")
    op.drop_table("studies")
