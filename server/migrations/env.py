"""Alembic environment: run with the connection `server.core.migrate` hands over."""

from alembic import context

import server.console.tables  # noqa: F401  (the console's tables join Base.metadata)
import server.live.tables  # noqa: F401  (and the live sessions')
import server.robot_study.tables  # noqa: F401  (and the robot study's)
import server.studies.tables  # noqa: F401  (and the studies)
from server.participants.tables import Base

connection = context.config.attributes["connection"]
context.configure(connection=connection, target_metadata=Base.metadata, render_as_batch=True)
with context.begin_transaction():
    context.run_migrations()
