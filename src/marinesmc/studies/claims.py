"""Every paper's claims, decided from metric records (each paper's ``claims`` in
:mod:`marinesmc.studies.papers`, the machinery in :mod:`marinesmc.studies.evidence`), and their plain-data form
(``claims.json``)."""

from __future__ import annotations

from typing import Any

from marinesmc.studies.evidence import Claim, Index
from marinesmc.studies.papers import PAPERS


def claims(records: list[dict[str, Any]], sensitivity: dict[str, str] | None = None) -> list[Claim]:
    """Every paper's claims, decided from our metric records; each decided one also over its sensitivity
    studies (``sensitivity``: study -> the study it re-tests; default: the built-in declarations)."""
    ix = Index(records)
    ix.sensitivity = sensitivity
    out: list[Claim] = []
    for mod in PAPERS.values():
        out.extend(mod.claims(ix))
    return out


def claims_json(records: list[dict[str, Any]], cl: list[Claim] | None = None) -> list[dict[str, Any]]:
    """The claims as plain data (for metrics consumers and tests)."""
    return [{"paper": c.paper, "claim": c.text, "verdict": c.verdict, "holds": c.holds, "evidence": c.evidence,
             "robustness": c.robustness if c.holds is not None else None, "robustness_detail": c.robustness_detail,
             "numbers": [{"scenario": sc, "metric": m, "channel": ch, "value": v} for sc, m, ch, v in c.numbers]}
            for c in (claims(records) if cl is None else cl)]
