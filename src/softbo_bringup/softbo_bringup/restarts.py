"""How often a dying node may be restarted before the campaign stops, and what to say then.

Plain Python, shared by `bringup`'s supervisor and the launch file, so both entry points stop
on the same rule: at most `max_restarts` restarts within any `window_s` seconds. A node that
dies for good (no GPU for MuJoCo, a bad parameter) would otherwise be restarted for ever while
the optimiser waits for it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Deque, Optional

DEFAULT_MAX_RESTARTS = 3
DEFAULT_WINDOW_S = 120.0


@dataclass
class RestartBudget:
    name: str
    max_restarts: int = DEFAULT_MAX_RESTARTS
    window_s: float = DEFAULT_WINDOW_S
    last_error: str = ''
    _exits: Deque[float] = field(default_factory=deque)

    def __post_init__(self):
        if self.max_restarts < 0:
            raise ValueError(f'max_restarts must be >= 0, got {self.max_restarts}')
        if not self.window_s > 0:
            raise ValueError(f'restart window must be > 0 s, got {self.window_s}')

    def note_output(self, line: str) -> None:
        """Remember the node's last non-empty line of error output (said when it stops)."""
        line = line.strip()
        if line:
            self.last_error = line[-300:]

    def exited(self, now_s: float) -> bool:
        """Record an exit at `now_s` (monotonic); True when a restart is still allowed."""
        self._exits.append(now_s)
        while self._exits and self._exits[0] < now_s - self.window_s:
            self._exits.popleft()
        return len(self._exits) <= self.max_restarts

    @property
    def recent_exits(self) -> int:
        return len(self._exits)

    def restart_message(self, code: Optional[int]) -> str:
        return (
            f'{self.name} exited with code {code}: restarting it (exit {self.recent_exits} '
            f'of at most {self.max_restarts} restarts in {self.window_s:g} s); last error: '
            f'{self.last_error or "(none)"}'
        )

    def stop_message(self, code: Optional[int]) -> str:
        return (
            f'campaign stopped: {self.name} died {self.recent_exits} times within '
            f'{self.window_s:g} s (at most {self.max_restarts} restarts allowed), last with '
            f'code {code}; its last error: {self.last_error or "(no output)"}'
        )
