"""The bare baseline for bench_load.py: one POST route inserting one row through SQLAlchemy.

Same engine settings as the study (SQLite: WAL, synchronous=FULL, BEGIN IMMEDIATE;
PostgreSQL: psycopg), uvicorn as `coachlab serve` runs it, a plain `def` route:
what a minimal FastAPI app on this machine serves, for the study's figures to be read against.

    python tests/bench/baseline_app.py --port 8001 --database-url sqlite:///base.db [--workers 2]
"""

from __future__ import annotations

import argparse
import os

import uvicorn
from fastapi import FastAPI
from pydantic import BaseModel
from sqlalchemy import Float, Integer, insert
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from server.core.db import make_engine


class Base(DeclarativeBase):
    pass


class Row(Base):
    __tablename__ = "baseline_rows"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    value: Mapped[float] = mapped_column(Float)


class Body(BaseModel):
    value: float


def create_app() -> FastAPI:
    engine = make_engine(os.environ["BASELINE_DATABASE_URL"], pool_size=8)
    Base.metadata.create_all(engine)
    app = FastAPI()

    @app.post("/rows", status_code=201)
    def add(body: Body) -> dict:
        with engine.begin() as conn:
            conn.execute(insert(Row).values(value=body.value))
        return {"ok": True}

    return app


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--database-url", required=True)
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    os.environ["BASELINE_DATABASE_URL"] = args.database_url
    uvicorn.run("tests.bench.baseline_app:create_app", factory=True, host="127.0.0.1", port=args.port,
                workers=args.workers, log_level="info")  # as `coachlab serve` logs: same work per request
