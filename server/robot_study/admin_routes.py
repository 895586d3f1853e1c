"""The researcher's side of the robot study: progress per algorithm and its CSV exports."""

from typing import Annotated

from fastapi import APIRouter, Depends

from server.console.audit import exported
from server.console.tokens import NOT_YOUR_STUDY, Researcher
from server.core.deps import DatabaseDep, RobotProtocolDep, SettingsDep, researcher_for
from server.core.errors import RESEARCHER_ONLY, documented
from server.core.export import CSVResponse, csv_export
from server.participants import service as participants
from server.participants.schemas import Summary
from server.robot_study import export as robot_export

router = APIRouter(prefix="/api/admin", tags=["admin"],
                   responses=documented((401, RESEARCHER_ONLY), (403, NOT_YOUR_STUDY)))
RobotResearcher = Annotated[Researcher, Depends(researcher_for("robot"))]
"""The admin, or a collaborator of the default robot study (these are its routes)."""


@router.get("/robot-study/summary", response_model=Summary)
async def get_summary(db: DatabaseDep, protocol: RobotProtocolDep, settings: SettingsDep, _: RobotResearcher) -> Summary:
    """Started, completed, active and abandoned robot-study participants per algorithm."""
    return Summary(**await db.run(participants.summary, kind="read", conditions=protocol.algorithms,
                                  active_minutes=settings.active_minutes, study="robot"))


def _export(name: str, doc: str):
    rows_from, columns = robot_export.EXPORTS[name]

    async def route(db: DatabaseDep, researcher: RobotResearcher) -> CSVResponse:
        await exported(db, actor=researcher.actor, study="robot", files=[name])
        return await csv_export(db, rows_from, columns, name)

    route.__doc__ = doc
    router.add_api_route(f"/export/{name}", route, methods=["GET"], response_class=CSVResponse,
                         name=name.removesuffix(".csv"))


_export("robot_participants.csv", "Every robot-study participant, one row each (score, feedback, curve's end).")
_export("robot_curves.csv", "Every point of every robot-study training curve.")
_export("robot_questionnaire.csv", "Every robot-study questionnaire answer, one row each.")
