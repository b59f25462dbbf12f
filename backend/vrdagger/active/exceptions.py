"""What the active loop refuses, one class per reason, so the API can map each to its status code.

InvalidBudget -> 422, NotInQueue -> 404, AlreadyDecided / DiscardedEpisode / RoundAlreadyOpen -> 409;
RetrainingElsewhere is met by the workers and the command line, not the API.
"""

from __future__ import annotations


class ActiveError(Exception):
    """Base of the active loop's errors."""


class InvalidBudget(ActiveError, ValueError):
    """A budget that is not a positive number (or a resource the loop does not know)."""


class NotInQueue(ActiveError, LookupError):
    """The episode or snippet is not waiting for review in this round."""


class AlreadyDecided(ActiveError):
    """The episode already has a different decision (or a different correction) in this round."""


class DiscardedEpisode(ActiveError):
    """The rollout was discarded: nobody reviews it or takes over from it."""


class RoundAlreadyOpen(ActiveError):
    """The task already has an open round, with other budgets than the ones asked for."""


class RetrainingElsewhere(ActiveError):
    """Another process is retraining the round (a `vrdagger loop` and a worker, or a redelivered task)."""
