"""campaign.json, typed: the record of every step (its definition's fingerprint, its status, its attempts) and of
every call, read and written here alone. The records change as the campaign runs (a step's status, its process),
so they are plain mutable dataclasses; `state_json` writes the optional fields only where they are set."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

STATUSES = ("pending", "waiting", "running", "done", "invalid", "interrupted", "failed", "stale")


@dataclasses.dataclass
class Call:
    """When, on which device and by which code (git commit and model code) a call of the campaign started."""

    started: str
    device: str
    commit: str | None
    model_code: str


@dataclasses.dataclass
class Attempt(Call):
    """One run of a step's command: its call's facts, the command, and once it ends its time and exit code."""

    command: list[str] = dataclasses.field(default_factory=list)
    finished: str | None = None
    wall_s: float | None = None
    rc: int | None = None


@dataclasses.dataclass
class StepRecord:
    """A step's state: its kind and output, the fingerprint of the definition that made it, its status, its
    attempts, and while it runs its process's id."""

    kind: str
    out: str
    fingerprint: str
    status: str
    attempts: list[Attempt]
    pid: int | None = None


@dataclasses.dataclass
class CampaignState:
    """A campaign folder's state: the campaign file, every call, every step's record by name."""

    campaign: str
    calls: list[Call]
    steps: dict[str, StepRecord]
    description: str = ""


def _set(obj: Any) -> dict:
    """A record's fields as data, those not set (None) left out."""
    return {k: v for k, v in dataclasses.asdict(obj).items() if v is not None}


def state_json(state: CampaignState) -> dict:
    return {
        "campaign": state.campaign,
        "calls": [_set(c) for c in state.calls],
        "steps": {name: _set(r) for name, r in state.steps.items()},
        "description": state.description,
    }


def state_from_json(data: object) -> CampaignState | None:
    """The state campaign.json holds, or None where it is not one (`state_json`'s shape)."""
    if not (
        isinstance(data, Mapping) and isinstance(data.get("steps"), Mapping) and isinstance(data.get("calls"), list)
    ):
        return None
    try:
        steps = {name: _record(r) for name, r in data["steps"].items()}
        calls = [Call(**c) for c in data["calls"]]
    except (TypeError, AttributeError, KeyError):
        return None
    if any(r.status not in STATUSES for r in steps.values()):
        return None
    return CampaignState(str(data.get("campaign", "")), calls, steps, str(data.get("description", "")))


def _record(data: Mapping) -> StepRecord:
    fields = dict(data)
    attempts = fields.pop("attempts")
    if not isinstance(attempts, list) or not isinstance(fields.get("status"), str):
        raise TypeError("not a step's record")
    return StepRecord(**fields, attempts=[Attempt(**a) for a in attempts])
