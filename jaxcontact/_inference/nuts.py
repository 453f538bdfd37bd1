"""The No-U-Turn sampler (blackjax) over many chains of many datasets at once: Stan's window
adaptation of every chain, then the draws in pieces (progress shown between them), and R-hat and
the effective sample size. What is sampled is an `AbstractTarget`: a log density of unconstrained
coordinates u for one dataset, and what each draw records.

Why blackjax: its samplers are pure functions of a log density, so that the whole chain (warm-up and
draws, for many chains and many datasets at once) is one `vmap`ped, jit-compiled JAX function of
arrays, which jaxcontact's compiled-executable cache keeps between processes. numpyro would need the
model restated in its modelling language, around the same JAX function.
"""

import abc
from collections.abc import Callable
import math
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float
import numpy as np

from .._util.arrays import as_array
from .._util.compiled import compiled

# The draws are taken in this many pieces, so that progress can be shown between them.
PIECES = 10


class AbstractTarget(eqx.Module):
    """What a sampler samples: the log density of one dataset at unconstrained coordinates u."""

    @abc.abstractmethod
    def log_density(self, u: Float[Array, " coordinates"], data) -> Float[Array, ""]:
        """The log posterior density (up to a constant) of `data` (one dataset) at u; -inf where
        it is not finite."""

    @abc.abstractmethod
    def record(self, u: Float[Array, " coordinates"]) -> tuple[Float[Array, " params"], Float[Array, ""]]:
        """What a draw at u records: (the parameters θ, the noise scale, NaN where none is sampled)."""


def warmup(seed, u0, target: AbstractTarget, data, num_warmup: int):
    """Stan's window adaptation (step size and a dense mass matrix) of every chain of every
    dataset (u0: dataset, chain, coordinate; `data`: leading axis dataset): (NUTS states,
    parameters, gradient evaluations), each with leading axes (dataset, chain)."""
    import blackjax
    from blackjax.adaptation.base import get_filter_adapt_info_fn

    datasets, chains = u0.shape[:2]
    keys = jax.random.split(jax.random.PRNGKey(seed), datasets * chains).reshape(datasets, chains, -1)
    info_fn = get_filter_adapt_info_fn(info_keys={"num_integration_steps"})

    def one(key, u, d):
        adaptation = blackjax.window_adaptation(
            blackjax.nuts,
            lambda x: target.log_density(x, d),
            is_mass_matrix_diagonal=False,
            adaptation_info_fn=info_fn,
        )
        (state, parameters), info = adaptation.run(key, u, num_warmup)
        return state, parameters, jnp.sum(info.info.num_integration_steps)

    inner = jax.vmap(one, in_axes=(0, 0, None))
    return jax.vmap(inner)(keys, u0, data)


def _scan(seed, piece, starts, parameters, target: AbstractTarget, data, length: int, fresh: bool):
    """`length` NUTS transitions of every chain from `starts`: NUTS states, or positions where
    `fresh` (each chain's state made there). Returns (the last states, and per transition
    (dataset, chain, length, ...): the positions, θ, the noise, divergent flags, acceptance
    rates, gradient evaluations)."""
    import blackjax

    datasets, chains = (starts if fresh else starts.position).shape[:2]
    key = jax.random.fold_in(jax.random.PRNGKey(seed), piece + 1)
    keys = jax.random.split(key, datasets * chains * length).reshape(datasets, chains, length, -1)

    def one(keys, start, parameters, d):
        kernel = blackjax.nuts(lambda x: target.log_density(x, d), **parameters)

        def step(state, key):
            state, info = kernel.step(key, state)
            theta, noise = target.record(state.position)
            rates = (info.is_divergent, info.acceptance_rate, info.num_integration_steps)
            return state, (state.position, theta, noise, *rates)

        return jax.lax.scan(step, kernel.init(start) if fresh else start, keys)

    inner = jax.vmap(one, in_axes=(0, 0, 0, None))
    return jax.vmap(inner)(keys, starts, parameters, data)


def draws(seed, piece, states, parameters, target: AbstractTarget, data, length: int):
    """`length` NUTS transitions of every chain from `states`: (new states, θ draws, noise draws,
    divergent flags, acceptance rates, gradient evaluations)."""
    states, out = _scan(seed, piece, states, parameters, target, data, length, fresh=False)
    return states, out[1:]


def transitions(seed, piece, positions, parameters, target: AbstractTarget, data, length: int):
    """`length` NUTS transitions of every chain, started afresh at `positions` (dataset, chain,
    coordinate) with `parameters` per chain (`step_size` (dataset, chain), `inverse_mass_matrix`
    (dataset, chain, coordinate, coordinate)), all traced: one compiled function serves every
    piece of a piecewise run, warm-up and draws, whatever their number. Returns (the last
    positions, and per transition (dataset, chain, length, ...): the positions, θ, the noise,
    divergent flags, acceptance rates, gradient evaluations)."""
    states, out = _scan(seed, piece, positions, parameters, target, data, length, fresh=True)
    return states.position, out


# A piecewise run: pieces of this many transitions; the step size's target acceptance rate; the
# warm-up's windows (fractions of its pieces): the step size alone, then the mass matrix's window
# too, then the step size again with that matrix.
PIECE = 10
TARGET_ACCEPTANCE = 0.8
WINDOWS = (0.3, 0.8)


def _adapted_mass(visited) -> np.ndarray:
    """Each dataset's covariance of the positions visited (dataset, chain, sample, coordinate),
    pooled over its chains and shrunk towards 1e-3·I as Stan does: (dataset, coordinate, coordinate)."""
    datasets, chains, samples, q = visited.shape
    x = visited.reshape(datasets, chains * samples, q)
    x = x - x.mean(axis=1, keepdims=True)
    n = x.shape[1]
    covariance = np.einsum("dni,dnj->dij", x, x) / max(n - 1, 1)
    return (n / (n + 5.0)) * covariance + 1e-3 * (5.0 / (n + 5.0)) * np.eye(q)


def sample_piecewise(
    name: str, seed, u0, target, data, num_warmup: int, num_samples: int, progress, what: str
):
    """NUTS from `u0` (dataset, chain, coordinate) in pieces of `PIECE` transitions, all by one
    compiled `transitions` (as `name`): a warm-up that adapts each chain's step size to an
    acceptance rate of 0.8 (multiplicatively, after each piece) and, over its middle window, a
    dense mass matrix per dataset (the covariance of the positions visited, pooled over chains),
    then the draws at the adapted parameters, progress shown between pieces. Meant for targets
    already near a standard normal in u (whitened), where a short warm-up serves. Returns (θ,
    noise, divergent, acceptance, gradient evaluations), each (dataset, chain, sample, ...), the
    warm-up's gradient evaluations (dataset, chain), and the adapted step sizes (dataset, chain)."""
    datasets, chains, q = u0.shape
    dtype = u0.dtype
    step = np.full((datasets, chains), 0.5)
    mass = np.broadcast_to(np.eye(q), (datasets, q, q)).copy()
    positions, seeds = u0, as_array(seed, jnp.int32)
    warm, drawn = math.ceil(num_warmup / PIECE), math.ceil(num_samples / PIECE)
    visited, warmup_steps, kept = [], np.zeros((datasets, chains)), []
    start = time.perf_counter()
    for piece in range(warm + drawn):
        parameters = dict(
            step_size=as_array(step, dtype),
            inverse_mass_matrix=as_array(np.broadcast_to(mass[:, None], (datasets, chains, q, q)), dtype),
        )
        args = (seeds, as_array(piece, jnp.int32), positions, parameters, target, data, PIECE)
        positions, out = compiled(name, transitions, args)
        out = [np.asarray(x) for x in out]
        if piece < warm:
            step = step * np.exp(np.clip(2.0 * (out[4].mean(axis=2) - TARGET_ACCEPTANCE), -1.5, 1.5))
            warmup_steps += out[5].sum(axis=2)
            if WINDOWS[0] * warm <= piece < WINDOWS[1] * warm:
                visited.append(out[0])
            if visited and piece + 1 >= WINDOWS[1] * warm and piece < WINDOWS[1] * warm:
                mass = _adapted_mass(np.concatenate(visited, axis=2))
            if piece + 1 == warm:
                report(progress, f"warm-up done in {time.perf_counter() - start:.1f} s", what)
        else:
            kept.append(out[1:])
            _drawn(progress, min((piece + 1 - warm) * PIECE, num_samples), num_samples, start, what)
    return _joined(kept, num_samples), warmup_steps, step


def diagnostics(values):
    """(R-hat, bulk ESS) of each quantity of each dataset: rank-normalised split R-hat and the
    bulk effective sample size (Vehtari et al. 2021), from draws (dataset, chain, sample, quantity)."""
    from blackjax.diagnostics import ess_bulk, rhat

    return jax.vmap(rhat)(values), jax.vmap(ess_bulk)(values)


def report(progress, text: str, what: str = "posterior") -> None:
    """`text` on stderr, prefixed `what:`, where `progress` is True."""
    if progress is True:
        print(f"{what}: {text}", file=sys.stderr, flush=True)


def _drawn(progress, done: int, total: int, start: float, what: str) -> None:
    """Progress after a piece of draws: `progress(done, total)` where it is a function, else a line."""
    if callable(progress):
        progress(done, total)
    elif progress:
        report(progress, f"draws {done}/{total} ({time.perf_counter() - start:.1f} s)", what)


def _joined(pieces, num_samples: int):
    """The pieces' (θ, noise, divergent, acceptance, gradient evaluations), each joined along the
    sample axis (2) and trimmed to `num_samples`."""
    return tuple(np.concatenate(x, axis=2)[:, :, :num_samples] for x in zip(*pieces, strict=True))


def run_warmup(name: str, seed, u0, target, data, num_warmup: int, progress, what: str = "posterior"):
    """`warmup`, compiled as `name + "_warmup"`, with progress: (states, parameters, gradient
    evaluations per dataset and chain)."""
    datasets, num_chains = u0.shape[:2]
    chains = f"{num_chains} chains" + (f" × {datasets} datasets" if datasets > 1 else "")
    report(progress, f"warm-up, {chains} × {num_warmup} steps (the first call compiles, minutes)", what)
    start = time.perf_counter()
    args = (as_array(seed, jnp.int32), u0, target, data, num_warmup)
    states, parameters, steps = compiled(name + "_warmup", warmup, args)
    jax.block_until_ready(states)
    report(progress, f"warm-up done in {time.perf_counter() - start:.1f} s", what)
    return states, parameters, np.asarray(steps)


def run_draws(
    name: str, seed, states, parameters, target, data, num_samples: int, progress, what: str = "posterior"
):
    """The draws, in `PIECES` pieces (progress between them, `progress` True or a function
    `(done, total)`), compiled as `name + "_draws"`, trimmed to `num_samples`: (θ, noise,
    divergent, acceptance, gradient evaluations), each (dataset, chain, sample, ...)."""
    length = math.ceil(num_samples / PIECES)
    pieces = []
    start = time.perf_counter()
    for piece in range(math.ceil(num_samples / length)):
        seeds = (as_array(seed, jnp.int32), as_array(piece, jnp.int32))
        args = (*seeds, states, parameters, target, data, length)
        states, out = compiled(name + "_draws", draws, args)
        pieces.append([np.asarray(x) for x in out])
        _drawn(progress, min((piece + 1) * length, num_samples), num_samples, start, what)
    return _joined(pieces, num_samples)


def check_settings(num_chains, num_samples, num_warmup, seed, progress: bool | Callable) -> None:
    """`ValueError`/`TypeError` for sampler settings that cannot work."""
    for name, (value, least, why) in dict(
        num_chains=(num_chains, 2, " (R-hat needs it)"),
        num_samples=(num_samples, 10, " (R-hat needs it)"),
        num_warmup=(num_warmup, 20, ""),
        seed=(seed, 0, ""),
    ).items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ValueError(f"`{name}` must be an integer ≥ {least}{why}, got {value!r}")
    if seed >= 2**31:
        raise ValueError(f"`seed` must be below 2^31, got {seed!r}")
    if not (progress in (True, False, None) or callable(progress)):
        raise TypeError("`progress` must be True, False, None or a function (done, total)")
