"""Operator sessions: create one on a scene; the data plane is the websocket it names."""

from __future__ import annotations

from datetime import datetime

from fastapi import APIRouter, Depends, HTTPException
from pydantic import BaseModel, Field
from sqlalchemy.orm import Session

from vrdagger.api.deps import get_db
from vrdagger.data.models import OperatorSession
from vrdagger.sim.scenes import UnknownScene, get_scene

router = APIRouter(tags=["sessions"])


class SessionCreate(BaseModel):
    scene_id: str = Field(min_length=1, max_length=64)


class SessionOut(BaseModel):
    id: str
    scene_id: str
    status: str
    created_at: datetime
    websocket: str


def _out(row: OperatorSession) -> SessionOut:
    return SessionOut(id=row.id, scene_id=row.scene_id, status=row.status, created_at=row.created_at,
                      websocket=f"/ws/sessions/{row.id}")


@router.post("/api/sessions", response_model=SessionOut, status_code=201)
def create_session(body: SessionCreate, db: Session = Depends(get_db)) -> SessionOut:
    try:
        get_scene(body.scene_id)
    except UnknownScene as error:
        raise HTTPException(status_code=404, detail=str(error)) from None
    row = OperatorSession(scene_id=body.scene_id)
    db.add(row)
    db.flush()
    return _out(row)


@router.get("/api/sessions/{session_id}", response_model=SessionOut)
def get_session(session_id: str, db: Session = Depends(get_db)) -> SessionOut:
    row = db.get(OperatorSession, session_id)
    if row is None:
        raise HTTPException(status_code=404, detail=f"unknown session {session_id!r}")
    return _out(row)
