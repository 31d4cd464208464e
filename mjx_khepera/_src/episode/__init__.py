"""Episodes: the one control step, the jitted batched rollout (`rollout`) and the traced episode (`trace`)."""
