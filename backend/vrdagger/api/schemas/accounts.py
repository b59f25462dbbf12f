"""Accounts on the wire: signing in, the current user, bearer tokens, headset pairing, user management."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from vrdagger.accounts.passwords import MIN_LENGTH
from vrdagger.accounts.users import NAME
from vrdagger.api.schemas.common import Hex32, UtcDatetime
from vrdagger.api.schemas.rows import RowOut

RoleName = Literal["operator", "manager", "admin"]  # vrdagger.data.models.ROLES
UserName = Field(pattern=NAME.pattern, max_length=64, description="1-64 letters, digits or . _ @ -")
Password = Field(min_length=1, max_length=256)  # what a login may send; a new password needs MIN_LENGTH


class Login(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = UserName
    password: str = Password


class UserOut(RowOut):
    id: Hex32
    name: str
    role: RoleName
    created_at: UtcDatetime
    disabled_at: UtcDatetime | None


class Me(BaseModel):
    """The signed-in user, and the CSRF token its cookie session must send back (null for a bearer token)."""

    user: UserOut
    csrf_token: str | None
    kind: Literal["cookie", "headset", "bearer"]


class TokenOut(BaseModel):
    """A bearer token for a script: send it as `Authorization: Bearer <token>`. Shown once."""

    token: str
    expires_at: UtcDatetime


class PairingCreated(BaseModel):
    """A code to type into the headset, once, before `expires_at`."""

    id: Hex32
    code: str = Field(pattern=r"^[0-9]{6}$")
    expires_at: UtcDatetime


class PairingOut(BaseModel):
    id: Hex32
    state: Literal["waiting", "paired", "expired", "revoked"]
    expires_at: UtcDatetime


class PairingClaim(BaseModel):
    model_config = ConfigDict(extra="forbid")
    code: str = Field(pattern=r"^[0-9]{6}$", description="the 6 digits the laptop shows")


class UserCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = UserName
    password: str = Field(min_length=MIN_LENGTH, max_length=256)
    role: RoleName = "operator"


class UserPatch(BaseModel):
    """What an admin changes on an account: its role, whether it may sign in, its password."""

    model_config = ConfigDict(extra="forbid", strict=True)  # `"disabled": 0` is no boolean
    role: RoleName | None = None
    disabled: bool | None = None
    password: str | None = Field(default=None, min_length=MIN_LENGTH, max_length=256)
