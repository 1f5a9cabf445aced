"""What the agents told each other: message and byte counts of a run (any swarm result)."""

from __future__ import annotations

import numpy as np

__all__ = ["communication_metrics"]


def communication_metrics(result) -> dict[str, object]:
    """Traffic of a run from the result's `messages_sent`, `bytes_sent`, `messages_lost` (N,)
    and `exchange_rounds` (T,): per-agent and total counts, the mean rate over the mission in
    kbit/s (what the video streams lose to control traffic), the copies lost on the way to
    each agent, the rounds per step."""
    duration = float(result.time[-1]) if len(result.time) > 1 else 0.0
    messages = np.asarray(result.messages_sent, dtype=int)
    sent = np.asarray(result.bytes_sent, dtype=int)
    rate = sent * 8 / 1e3 / duration if duration > 0 else np.zeros(len(sent))
    rounds = np.asarray(result.exchange_rounds, dtype=int)
    lost = np.asarray(result.messages_lost, dtype=int)
    if lost.size == 0:  # a trace written before losses were recorded
        lost = np.zeros(len(sent), dtype=int)
    return {
        "messages_sent": {"per_agent": messages.tolist(), "total": int(messages.sum())},
        "bytes_sent": {"per_agent": sent.tolist(), "total": int(sent.sum())},
        "traffic_kbps": {"per_agent": rate.tolist(), "total": float(rate.sum())},
        "messages_lost": {"per_agent": lost.tolist(), "total": int(lost.sum())},
        "exchange_rounds_per_step": int(rounds.max()) if rounds.size else 0,
    }
