"""What the participant's page reads before registering: the protocol to render."""

from fastapi import APIRouter

from server.core.deps import ProtocolDep
from server.dog.schemas import StudyOut
from study.dog.protocol import Protocol

router = APIRouter(prefix="/api/study", tags=["study"])


@router.get("", response_model=StudyOut)
async def get_study(protocol: ProtocolDep) -> StudyOut:
    """The grid, the example behaviours, the slider and the texts the page renders."""
    return study_out(protocol)


def study_out(protocol: Protocol) -> StudyOut:
    """What a dog study's page renders of its protocol."""
    return StudyOut(
        layout=protocol.layout,
        examples={name: protocol.path(name) for name in protocol.examples},
        example_order=protocol.examples,
        final_episode=protocol.final_episode,
        texts=protocol.texts,
    )
