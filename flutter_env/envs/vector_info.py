"""Gymnasium's vector ``info`` layout, built from arrays (no per-env Python loop on a step).

Gymnasium's vector envs (``SyncVectorEnv._add_info``) batch the single env's info dicts:
every key holds an array over the sub-envs, paired with a bool mask ``_key`` saying which
sub-envs reported it; a nested dict (``reward_terms``, ``scenario``, ``final_info``) is
batched recursively; ``final_obs`` is an object array of observations. Entries whose mask
is false hold zeros (``None`` in object arrays), as in ``SyncVectorEnv``.
:class:`~flutter_env.envs.vector.FinFlutterVectorEnv` writes the same layout and values,
so Gymnasium's vector wrappers (``DictInfoToList``, ``RecordEpisodeStatistics``…) and
clients that read ``final_info`` work on it unchanged.
"""

from __future__ import annotations

import numpy as np


def masked(values: dict, mask: np.ndarray, every: bool = False) -> dict:
    """``values`` (arrays over the sub-envs, nested dicts allowed) in the vector layout under ``mask``.

    The arrays are used as they are (callers pass fresh ones, or read-only ones that they
    share between steps); entries outside ``mask`` are cleared to 0 / ``None`` (in a copy of a
    read-only array) so that they carry nothing from an ignored step. ``every``: the
    caller knows that ``mask`` is all true (the common step: nothing to check or clear), and
    every ``_key`` is that one array, which must be read-only (so that no key's mask changes
    another's; the env keeps one for all its steps).
    """
    if every:
        assert not mask.flags.writeable
        return _masked(values, None, mask, shared=True)
    if not mask.any():  # no sub-env reports these keys: absent, as in SyncVectorEnv
        return {}
    return _masked(values, None if mask.all() else ~mask, mask)


def _masked(values: dict, off: np.ndarray | None, mask: np.ndarray, shared: bool = False) -> dict:
    out: dict = {}
    for key, v in values.items():
        if type(v) is dict:  # (the env's info values: plain dicts and arrays)
            out[key] = _masked(v, off, mask, shared)
        else:
            if off is not None:
                if not v.flags.writeable:  # (a value the env shares between steps: cleared in a copy)
                    v = v.copy()
                v[off] = None if v.dtype == object else 0
            out[key] = v
        out["_" + key] = mask if shared else mask.copy()
    return out


def merge(a: dict, b: dict) -> dict:
    """Two vector infos with disjoint masks in one (keys of both; masks or-ed, values where set)."""
    out = dict(a)
    for key, v in b.items():
        if key.startswith("_") or key not in out:
            continue
        if isinstance(v, dict):
            out[key] = merge(out[key], v)
        else:
            m = b[f"_{key}"]
            arr = out[key].copy()
            arr[m] = v[m]
            out[key] = arr
    for key, v in b.items():
        if key not in a:
            out[key] = v
        elif key.startswith("_"):
            out[key] = a[key] | v
    return out


def column(values: list, n: int, idx: np.ndarray, like) -> np.ndarray:
    """An ``(n,)`` array holding ``values`` at rows ``idx``; its dtype as ``_add_info`` picks for ``like``."""
    if type(like) in (int, float, bool) or isinstance(like, np.number):
        arr = np.zeros(n, dtype=type(like))
    else:
        arr = np.full(n, None, dtype=object)
    arr[idx] = values
    return arr


def from_columns(columns: dict, n: int, idx: np.ndarray) -> dict:
    """The vector info of sub-envs ``idx`` from their values by key (lists in ``idx``'s order; dicts nest)."""
    if not len(idx):
        return {}
    vals = {key: (from_columns(v, n, idx) if isinstance(v, dict) else column(v, n, idx, v[0]))
            for key, v in columns.items()}
    mask = np.zeros(n, bool)
    mask[idx] = True
    return _masks_only(vals, mask)


def _masks_only(vals: dict, mask: np.ndarray) -> dict:
    out: dict = {}
    for key, v in vals.items():
        out[key] = v
        out[f"_{key}"] = mask.copy()
    return out
