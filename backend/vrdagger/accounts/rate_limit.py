"""Rate limits on what guesses secrets: failed logins (per client address and per account name: a right password
spends nothing, so a lab's scripts and browsers signing in often are never refused) and pairing claims (every
claim, per client address and over all clients: a 6-digit code must not be found by many addresses at once).

Moving windows from the `limits` library, kept in this process's memory: one app process serves the API
(`vrdagger up`), and a restart forgetting the counts costs an attacker a restart's wait each time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from limits import RateLimitItem, parse
from limits.storage import MemoryStorage
from limits.strategies import MovingWindowRateLimiter


@dataclass
class Limit:
    """`hit(key)` is False once `key` spent what `rule` allows (e.g. "10/minute"); `retry_after_s(key)` says when
    the next try may come."""

    rule: str
    _item: RateLimitItem = field(init=False)
    _limiter: MovingWindowRateLimiter = field(init=False)

    def __post_init__(self) -> None:
        self._item = parse(self.rule)
        self._limiter = MovingWindowRateLimiter(MemoryStorage())

    def hit(self, key: str) -> bool:
        return self._limiter.hit(self._item, key)

    def allows(self, key: str) -> bool:
        """Whether `key` has tries left, without spending one."""
        return self._limiter.test(self._item, key)

    def retry_after_s(self, key: str) -> int:
        import time

        reset = self._limiter.get_window_stats(self._item, key).reset_time
        return max(1, int(reset - time.time()) + 1)


@dataclass
class AuthLimits:
    """The app's limits (one set per app instance)."""

    login_per_address: Limit = field(default_factory=lambda: Limit("20/minute"))
    login_per_name: Limit = field(default_factory=lambda: Limit("10/minute"))
    pairing_per_address: Limit = field(default_factory=lambda: Limit("10/minute"))
    pairing_overall: Limit = field(default_factory=lambda: Limit("60/minute"))
