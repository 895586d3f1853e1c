"""The console's collaborator tokens and audit log (docs/console.md).

A branch of its own off 0004 (`server.core.migrate` upgrades every head), so it merges with
other branches' revisions in any order.

Revision ID: console_0001
"""

import sqlalchemy as sa
from alembic import op

revision = "console_0001"
down_revision = "0004"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "collaborator_tokens",
        sa.Column("id", sa.String(16), primary_key=True),
        sa.Column("secret_hash", sa.String(64), nullable=False),
        sa.Column("studies", sa.JSON, nullable=False),
        sa.Column("label", sa.Text, nullable=False, server_default=""),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("revoked_at", sa.DateTime(timezone=True)),
    )
    op.create_table(
        "audit_log",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("actor", sa.String(160), nullable=False),
        sa.Column("action", sa.String(16), nullable=False),
        sa.Column("study", sa.String(64)),
        sa.Column("detail", sa.JSON, nullable=False),
    )
    op.create_index("ix_audit_log_study", "audit_log", ["study"])


def downgrade() -> None:
    op.drop_index("ix_audit_log_study", "audit_log")
    op.drop_table("audit_log")
    op.drop_table("collaborator_tokens")
