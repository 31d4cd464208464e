"""Pareto utilities: dominance, non-dominated layers, global fronts and the hypervolume.

Every function here takes objectives TO MINIMISE, shape (n, m) (negate an objective to maximise it), and is a
pure, jittable function of fixed shapes (masks, never dynamic sizes). These are the building blocks of the
elitist PDE step (Abbass, Sarker & Newton, CEC 2001; Chin & Teo 2008, Section III, steps 3.1-3.2) and of the
experiments' "global" Pareto front over repeated runs.

Choices the sources leave open:
- A row with any NaN or +-inf is *invalid* (a diverged simulation, an objective that ran off): it is dominated
  by every valid row and dominates nothing; invalid rows do not dominate one another, so together they form the
  last layer. The hypervolume ignores them.
- Dominance is the usual weak one: a dominates b iff a <= b in every objective and a < b in at least one.
  Equal rows (duplicates) do not dominate each other, so ties share a layer.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def valid_rows(objectives: jax.Array) -> jax.Array:
    """(n, m) -> (n,) bool: True where every objective of a row is finite (no NaN, no +-inf)."""
    return jnp.all(jnp.isfinite(objectives), axis=-1)


def dominates(a: jax.Array, b: jax.Array) -> jax.Array:
    """(..., m), (..., m) -> (...) bool: row a dominates row b by its values, a valid (a row with NaN or +-inf
    dominates nothing; against an invalid b the values decide, and `domination_matrix` ranks every invalid row
    below every valid one)."""
    return valid_rows(a) & jnp.all(a <= b, axis=-1) & jnp.any(a < b, axis=-1)


def domination_matrix(objectives: jax.Array) -> jax.Array:
    """(n, m) -> (n, n) bool, entry [i, j] True iff row i dominates row j (NaN rows are worst)."""
    valid = valid_rows(objectives)
    # A valid row dominates every invalid one; no invalid row dominates anything.
    return dominates(objectives[:, None, :], objectives[None, :, :]) | (valid[:, None] & ~valid[None, :])


def nondominated_mask(objectives: jax.Array, where: jax.Array | None = None) -> jax.Array:
    """(n, m) -> (n,) bool: True for members no other member dominates.

    `where` (n,) bool restricts the comparison to a subset: rows outside it are neither dominated-checked
    against nor returned as non-dominated.
    """
    dominated_by = domination_matrix(objectives)
    if where is None:
        return ~jnp.any(dominated_by, axis=0)
    return where & ~jnp.any(dominated_by & where[:, None], axis=0)


def nondominated_ranks(objectives: jax.Array) -> jax.Array:
    """(n, m) -> (n,) int32 non-dominated layer of each row: 0 = first front, 1 = the next, ...

    Peels fronts in a `lax.while_loop` (at most n iterations of an O(n^2) test), so it jits and vmaps.
    """
    n = objectives.shape[0]
    dominates = domination_matrix(objectives)

    def cond(carry: tuple[jax.Array, jax.Array, jax.Array]) -> jax.Array:
        _, remaining, _ = carry
        return jnp.any(remaining)

    def body(carry: tuple[jax.Array, jax.Array, jax.Array]):
        ranks, remaining, layer = carry
        front = remaining & ~jnp.any(dominates & remaining[:, None], axis=0)
        return jnp.where(front, layer, ranks), remaining & ~front, layer + 1

    init = (jnp.full((n,), n, jnp.int32), jnp.ones((n,), bool), jnp.int32(0))
    ranks, _, _ = jax.lax.while_loop(cond, body, init)
    return ranks


def extreme_layers(objectives: jax.Array) -> jax.Array:
    """(n, m) -> (n,) int32 layers by "optimal in at least one objective" (Chin & Teo 2008, step 3.2's own
    definition of non-dominated): layer 0 holds every row with the least value of some objective, layer 1 the
    same among the rows left, and so on.

    Ties: every row sharing an objective's least value is in the layer. Invalid rows (NaN or +-inf) are optimal
    in nothing while a valid row is left, then form the last layer together. Peels in a `lax.while_loop`.
    """
    n = objectives.shape[0]
    valid = valid_rows(objectives)

    def cond(carry: tuple[jax.Array, jax.Array, jax.Array]) -> jax.Array:
        _, remaining, _ = carry
        return jnp.any(remaining)

    def body(carry: tuple[jax.Array, jax.Array, jax.Array]):
        ranks, remaining, layer = carry
        candidates = remaining & valid
        least = jnp.min(jnp.where(candidates[:, None], objectives, jnp.inf), axis=0)
        optimal = candidates & jnp.any(objectives == least[None, :], axis=1)
        layer_rows = jnp.where(jnp.any(candidates), optimal, remaining)
        return jnp.where(layer_rows, layer, ranks), remaining & ~layer_rows, layer + 1

    init = (jnp.full((n,), n, jnp.int32), jnp.ones((n,), bool), jnp.int32(0))
    ranks, _, _ = jax.lax.while_loop(cond, body, init)
    return ranks


def global_front_mask(objectives: jax.Array, where: jax.Array | None = None) -> jax.Array:
    """The Pareto front of a union of runs (the paper's "global" front over its repeats).

    objectives: (..., n, m), leading axes (runs, ...) flattened into one union; where: optional (..., n) bool
    selecting the members that take part (e.g. each run's final front). Returns (..., n) bool, True for members
    that no member of any run dominates. Duplicates across runs are all kept; see `first_occurrence_mask`.
    """
    m = objectives.shape[-1]
    flat = objectives.reshape(-1, m)
    flat_where = None if where is None else where.reshape(-1)
    return nondominated_mask(flat, flat_where).reshape(objectives.shape[:-1])


def first_occurrence_mask(objectives: jax.Array, where: jax.Array | None = None) -> jax.Array:
    """(n, m) -> (n,) bool: True for the first row (in index order) of each distinct objective vector.

    Counts distinct solutions of a front (the paper's tables list each trade-off once). NaN rows are never
    equal to anything, so each is its own first occurrence (if selected by `where`).
    """
    n = objectives.shape[0]
    where = jnp.ones((n,), bool) if where is None else where
    equal = jnp.all(objectives[:, None, :] == objectives[None, :, :], axis=-1)
    earlier = jnp.tril(jnp.ones((n, n), bool), k=-1)  # [j, i] True iff i < j
    duplicate_of_earlier = jnp.any(equal & earlier & where[None, :], axis=1)
    return where & ~duplicate_of_earlier


def hypervolume(objectives: jax.Array, reference: jax.Array, where: jax.Array | None = None) -> jax.Array:
    """Exact hypervolume (to minimise) of the region dominated by the rows and bounded by `reference`.

    objectives: (n, m); reference: (m,); where: optional (n,) bool. Rows with NaN, outside `where`, or not
    strictly better than the reference in every objective are ignored; dominated rows add nothing, so the
    whole population can be passed. Exact for any m: a sweep in 2-D (O(n log n)) and, above, slicing along the
    last objective (O(n^(m-1) log n)): fine for m <= 3 at population sizes.
    """
    reference = jnp.asarray(reference, objectives.dtype)
    use = valid_rows(objectives) & jnp.all(objectives < reference, axis=-1)
    if where is not None:
        use = use & where
    return _hypervolume(objectives, reference, use)


def _hypervolume(points: jax.Array, reference: jax.Array, use: jax.Array) -> jax.Array:
    m = points.shape[-1]
    if m == 1:
        return jnp.max(jnp.where(use, reference[0] - points[:, 0], 0.0))
    if m == 2:
        return _hypervolume_2d(points, reference, use)
    # Slice along the last objective: between consecutive levels z_k < z_{k+1} the cross-section is the
    # (m-1)-D hypervolume of the used points with z <= z_k.
    z = jnp.where(use, points[:, -1], reference[-1])
    order = jnp.argsort(z)
    z_sorted = z[order]
    heights = jnp.append(z_sorted[1:], reference[-1]) - z_sorted
    head, head_ref = points[:, :-1], reference[:-1]

    def section(level: jax.Array) -> jax.Array:
        return _hypervolume(head, head_ref, use & (z <= level))

    return jnp.sum(heights * jax.vmap(section)(z_sorted))


def _hypervolume_2d(points: jax.Array, reference: jax.Array, use: jax.Array) -> jax.Array:
    # Unused points are moved onto the reference corner, where they add zero width and zero height.
    x = jnp.where(use, points[:, 0], reference[0])
    y = jnp.where(use, points[:, 1], reference[1])
    order = jnp.lexsort((y, x))
    x, y = x[order], y[order]
    best_y = jax.lax.cummin(y)
    widths = jnp.append(x[1:], reference[0]) - x
    return jnp.sum(widths * (reference[1] - best_y))
