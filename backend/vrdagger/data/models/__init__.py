"""SQLAlchemy 2 models. Every change here comes with an alembic migration in data/migrations/versions/.

The DDL is portable: strings, integers, floats, booleans, timestamps with time zone and JSON only, with named
CHECK constraints for the closed vocabularies (`vocabularies`), so the same migrations run on SQLite and
PostgreSQL. The episode store (data/store.py) holds the per-step arrays; these tables hold what is searched and
counted.

This package's index: it imports every model, so `Base.metadata` holds every table (alembic reads it) and
`from vrdagger.data.models import Episode` works for any model.
"""

from vrdagger.data.models.base import NAMING, Base, new_id, utc_now
from vrdagger.data.models.catalog import Embodiment, Scene, Task
from vrdagger.data.models.credentials import Credential, PairingCode
from vrdagger.data.models.datasets import Dataset
from vrdagger.data.models.episodes import Episode, Segment
from vrdagger.data.models.reviews import CollectionTime, ReviewDecision, Snippet
from vrdagger.data.models.rounds import Budget, Round
from vrdagger.data.models.training import Checkpoint, Evaluation, TrainingRun
from vrdagger.data.models.users import OperatorSession, User
from vrdagger.data.models.vocabularies import (
    CREDENTIAL_KINDS,
    DECISIONS,
    DIFFICULTIES,
    EPISODE_KINDS,
    EPISODE_STATUSES,
    JOB_STATUSES,
    METHODS,
    ROLES,
    SEGMENT_ACTORS,
)

__all__ = [
    "CREDENTIAL_KINDS",
    "DECISIONS",
    "DIFFICULTIES",
    "EPISODE_KINDS",
    "EPISODE_STATUSES",
    "JOB_STATUSES",
    "METHODS",
    "NAMING",
    "ROLES",
    "SEGMENT_ACTORS",
    "Base",
    "Budget",
    "Checkpoint",
    "CollectionTime",
    "Credential",
    "Dataset",
    "Embodiment",
    "Episode",
    "Evaluation",
    "OperatorSession",
    "PairingCode",
    "ReviewDecision",
    "Round",
    "Scene",
    "Segment",
    "Snippet",
    "Task",
    "TrainingRun",
    "User",
    "new_id",
    "utc_now",
]
