"""Live sessions record their reading of the robot (docs/robot.md, "Two readings") and the robot's settings.

Off 0003; `server.core.migrate` upgrades every head, so it merges with other branches in any order.
Sessions made before it are the paper reading with the default robot (robot_config NULL).

Revision ID: live_0002
"""

import sqlalchemy as sa
from alembic import op

revision = "live_0002"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("live_sessions") as batch:
        batch.add_column(sa.Column("reading", sa.String(16), nullable=False, server_default="paper"))
        batch.add_column(sa.Column("robot_config", sa.JSON))


def downgrade() -> None:
    with op.batch_alter_table("live_sessions") as batch:
        batch.drop_column("robot_config")
        batch.drop_column("reading")
