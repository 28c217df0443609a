"""Campaign ids and trial ids that are unique for ever (plain Python).

A campaign id is 39 random bits from `secrets`, written as 10 hex digits. It is the one
deliberate exception to "randomness only through seeded generators": its whole point is
that no two campaigns (on this machine or another, today or next year) draw the same one,
so it must not be reproducible. It is drawn once, when the bag is created, and kept across
every resume of that bag.

A trial id (RunTrial's uint64) is `campaign key << 24 | counter`: the campaign's 39 bits in
bits 24..62 (bit 63 stays 0, so every consumer that reads ids as signed 64-bit integers sees
the same positive number) and a per-campaign attempt counter in the low 24 bits (16.7 million
RunTrial calls, pause polls included, per campaign). Every attempt takes the next counter.
Two campaigns share an id only if they drew the same 39-bit key.

Resume: a killed optimiser may have sent ids it never recorded (the attempt in progress, pause
polls). So the counter is reserved ahead in blocks, in the bag's metadata (custom_data
`softbo.trial_ids`, rewritten with metadata.yaml before the first id of each block is used);
a resumed campaign starts after the reserved block, and skips every id already in the bag.
"""

from __future__ import annotations

import json
import secrets
from typing import Callable, Iterable, Optional

KEY_BITS = 39
COUNTER_BITS = 24
COUNTER_LIMIT = 1 << COUNTER_BITS
RESERVE_BLOCK = 256
CUSTOM_DATA_KEY = 'softbo.trial_ids'


def new_campaign_id() -> str:
    key = 0
    while key == 0:  # 0 would make the first ids look like a pre-campaign-id bag's
        key = secrets.randbits(KEY_BITS)
    return f'{key:010x}'


def campaign_key(campaign_id: str) -> int:
    """The integer key of a campaign id; ValueError if it is not one."""
    try:
        key = int(campaign_id, 16)
    except (TypeError, ValueError):
        raise ValueError(f'campaign id {campaign_id!r} is not a hex number') from None
    if not 0 < key < (1 << KEY_BITS):
        raise ValueError(f'campaign id {campaign_id!r} is outside 1..2^{KEY_BITS}-1')
    return key


def trial_id(campaign_id: str, counter: int) -> int:
    if not 0 < counter < COUNTER_LIMIT:
        raise RuntimeError(f'campaign {campaign_id} has used all {COUNTER_LIMIT - 1} trial ids')
    return (campaign_key(campaign_id) << COUNTER_BITS) | counter


def counter_of(campaign_id: str, tid: int) -> Optional[int]:
    """The counter of an id of this campaign, or None if the id is another campaign's."""
    if int(tid) >> COUNTER_BITS != campaign_key(campaign_id):
        return None
    return int(tid) & (COUNTER_LIMIT - 1)


def reservation_text(campaign_id: str, reserved_through: int) -> str:
    return json.dumps(
        {'campaign_id': campaign_id, 'reserved_through': int(reserved_through)}, sort_keys=True
    )


def read_reservation(custom_data: dict) -> tuple:
    """(campaign_id or None, reserved_through) from a bag's custom_data."""
    raw = (custom_data or {}).get(CUSTOM_DATA_KEY)
    if not raw:
        return None, 0
    try:
        doc = json.loads(raw)
        cid = str(doc['campaign_id'])
        campaign_key(cid)
        return cid, int(doc.get('reserved_through', 0))
    except (ValueError, KeyError, TypeError):
        return None, 0


class TrialIds:
    """The ids of one campaign session, in order; an iterator for campaign.Campaign.

    `reserve(campaign_id, through)` must persist the reservation before returning (the node
    writes it into the bag's metadata); `used` are ids never to hand out (those in the bag).
    """

    def __init__(
        self,
        campaign_id: str,
        *,
        first_counter: int = 1,
        reserve: Callable[[str, int], None] = lambda cid, through: None,
        used: Iterable[int] = (),
        block: int = RESERVE_BLOCK,
    ):
        campaign_key(campaign_id)
        self.campaign_id = campaign_id
        self.next_counter = max(1, int(first_counter))
        self.reserved_through = self.next_counter - 1
        self._reserve = reserve
        self._used = set(int(u) for u in used)
        self._block = int(block)

    @classmethod
    def resuming(
        cls, campaign_id: str, reserved_through: int, recorded_ids: Iterable[int], **kw
    ) -> 'TrialIds':
        recorded = [int(t) for t in recorded_ids]
        mine = [c for c in (counter_of(campaign_id, t) for t in recorded) if c is not None]
        first = max([int(reserved_through)] + mine) + 1
        return cls(campaign_id, first_counter=first, used=recorded, **kw)

    def __iter__(self):
        return self

    def __next__(self) -> int:
        while True:
            counter = self.next_counter
            tid = trial_id(self.campaign_id, counter)
            if counter > self.reserved_through:
                through = min(COUNTER_LIMIT - 1, counter + self._block - 1)
                self._reserve(self.campaign_id, through)
                self.reserved_through = through
            self.next_counter += 1
            if tid not in self._used:
                return tid
