"""The host memory that builds keep for later builds.

A build's large arrays (1 MiB and more) are mapped on their own; when released they are kept mapped, up to a limit
(1 GiB by default, or the environment variable TRBVH_BLOCK_CACHE_MB), so that the next build reuses pages the kernel
has already zeroed instead of faulting in fresh ones.
"""

from __future__ import annotations

import operator

from . import _core


def host_memory() -> dict:
    """{"cached_bytes": bytes kept for later builds, "cache_limit_bytes": the most that is kept}."""
    return dict(_core.host_memory())


def set_host_cache_limit(limit_bytes: int) -> None:
    """Keeps at most `limit_bytes` of released blocks for later builds (0: none); kept blocks beyond it are freed."""
    if isinstance(limit_bytes, bool):
        raise TypeError("limit_bytes must be an int, got bool")
    try:
        n = operator.index(limit_bytes)
    except TypeError:
        raise TypeError(f"limit_bytes must be an int, got {type(limit_bytes).__name__}") from None
    if n < 0:
        raise ValueError(f"limit_bytes must be >= 0, got {n}")
    _core.set_host_cache_limit(n)


def release_host_memory() -> None:
    """Frees the blocks kept for later builds; the limit stays."""
    _core.release_host_memory()
