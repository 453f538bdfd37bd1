"""Powers with finite derivatives at zero, for the force laws' δ^β and |v|^γ."""

import jax.numpy as jnp


def power(x, p):
    """`x**p` for `x ≥ 0`, with `0**0 = 1`, exact fast paths for the exponents the models use, and
    derivatives that stay finite at `x = 0` (the double-`where` trick)."""
    static = isinstance(p, (int, float))
    if static and p == 0:
        return jnp.ones_like(x)
    if static and p == 1:
        return x
    positive = x > 0
    safe = jnp.where(positive, x, 1.0)
    if static:
        fast = {0.25: lambda s: jnp.sqrt(jnp.sqrt(s)), 0.5: jnp.sqrt, 1.5: lambda s: s * jnp.sqrt(s)}
        value = fast.get(p, lambda s: s**p)(safe)
        return jnp.where(positive, value, 0.0)
    value = jnp.exp(p * jnp.log(safe))
    return jnp.where(positive, value, jnp.where(p == 0, 1.0, 0.0))


def signed_power(v, p):
    """`sign(v)·|v|**p`, differentiable at `v = 0` for any `p > 0`."""
    if isinstance(p, (int, float)) and p == 1:
        return v
    return jnp.sign(v) * power(jnp.abs(v), p)
