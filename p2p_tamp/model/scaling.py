"""Platt scaling of the relation decoder's probabilities, for the goal score.

The goal score is a product of raw probabilities held against an absolute ε_s, so a checkpoint
that decides as well as another but less confidently (one trained on noisy masks: `on(·, table)`
0.86–0.93 where the shipped delta says 0.98–1.00) plans worse although its calibrated
thresholds decide as well. Per predicate, p' = σ(a · logit(p) + b), with (a, b) fitted on
held-out transitions by maximum likelihood (`training.calibration.calibrate_scaling`), maps the
probabilities to frequencies. A checkpoint holds it in config.json (`extra["score_scaling"]`)
only when it was calibrated so; without it the raw probabilities are scored, as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Final

import torch
from torch import Tensor

from p2p_tamp.model.decoders import Relations
from p2p_tamp.vocabulary import FEASIBILITY_PREDICATES, SPATIAL_PREDICATES, UNARY_PREDICATES

#: The key of config.json's "extra" that holds the scaling.
SCALING_KEY: Final = "score_scaling"
_EPS: Final = 1e-6


@dataclass(frozen=True)
class ScoreScaling:
    """predicate → (a, b) of p' = σ(a · logit(p) + b); predicates not named stay as they are."""

    coefficients: Mapping[str, tuple[float, float]]

    @classmethod
    def from_extra(cls, extra: Mapping[str, Any], where: str) -> ScoreScaling | None:
        """The scaling a checkpoint's config.json `extra` holds, or None; ValueError naming
        `where` when it is malformed."""
        if SCALING_KEY not in extra:
            return None
        data = extra[SCALING_KEY]
        known = (*UNARY_PREDICATES, *SPATIAL_PREDICATES, *FEASIBILITY_PREDICATES)
        if not isinstance(data, Mapping) or not all(
            k in known and isinstance(v, list | tuple) and len(v) == 2 for k, v in data.items()
        ):
            raise ValueError(f"{where}: {SCALING_KEY} must map predicates to [a, b]")
        return cls({str(k): (float(v[0]), float(v[1])) for k, v in data.items()})

    def _group(self, probabilities: Tensor, names: tuple[str, ...]) -> Tensor:
        a = torch.tensor([self.coefficients.get(n, (1.0, 0.0))[0] for n in names])
        b = torch.tensor([self.coefficients.get(n, (1.0, 0.0))[1] for n in names])
        logit = torch.logit(probabilities.clamp(_EPS, 1 - _EPS))
        return torch.sigmoid(a.to(logit) * logit + b.to(logit))

    def apply(self, relations: Relations) -> Relations:
        """The scaled probabilities (same shapes)."""
        return Relations(
            self._group(relations.unary, UNARY_PREDICATES),
            self._group(relations.spatial, SPATIAL_PREDICATES),
            self._group(relations.feasibility, FEASIBILITY_PREDICATES),
        )
