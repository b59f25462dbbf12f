"""What the home view and the lab manager's dashboard read beyond the round API: the tasks an operator can
start, a round's training curves, the evaluation table and the operator's collection time per method."""

from __future__ import annotations

from pydantic import BaseModel, Field

from vrdagger.api.schemas.rounds import Method


class TaskOption(BaseModel):
    """One task with one embodiment, as the home view offers it (the scene the operator page loads)."""

    task: str
    name: str
    embodiment: str
    scene_id: str
    difficulties: list[str]
    modes: list[str] = Field(description="the live modes a new session can start in without more arguments")


class LossCurve(BaseModel):
    checkpoint: str = Field(description="DATA_DIR-relative")
    epochs: int
    loss: list[float] = Field(description="mean training loss per epoch")


class RoundTraining(BaseModel):
    """The loss curves of the policy that collected the round and of its retraining (null before it starts)."""

    round_id: str
    collecting: LossCurve | None
    retraining: LossCurve | None


class EvaluationRow(BaseModel):
    """One row of the paper's Table I shape: a method's policy after a number of rounds, success per difficulty."""

    method: str
    round_index: int = Field(description="the round this policy collected (0: the base policy)")
    round_id: str
    checkpoint: str | None = Field(description="the policy, DATA_DIR-relative")
    success: dict[str, float] = Field(description="difficulty -> success rate (0..1)")
    episodes: dict[str, int] = Field(description="difficulty -> evaluated episodes")


class EvaluationTable(BaseModel):
    task: str
    difficulties: list[str]
    rows: list[EvaluationRow]


class MethodCollectionTime(BaseModel):
    """The operator's time per kept sample of one method: the total of its rounds' CollectionTime rows
    (rejected reviews included: they were paid for) over the samples kept."""

    method: Method
    samples: int
    reviews: int = Field(description="CollectionTime rows (samples and reviews without a sample)")
    review_s: float
    alignment_s: float
    correction_s: float
    total_s: float
    seconds_per_sample: float | None = Field(description="null before the first kept sample")


class CollectionTimes(BaseModel):
    task: str | None
    methods: list[MethodCollectionTime]
