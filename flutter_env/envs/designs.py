"""Friction-sheet designs: passive alternatives the same environment evaluates.

A design is a set of LuGre parameters for the friction sheet (paper Section 5.4,
Table 3/4). The named designs scale Table 3 as the paper's pressure study would:
the pressing force acts on the static/Coulomb levels ``F_s, F_c`` (Table 4: they
depend on pressure), the material and geometry terms ``σ0, σ1`` stay.

* ``none``    — no sheet (LuGre switched off);
* ``light``   — ``F_c, F_s`` ×0.1 (a lightly pressed sheet: a tenth of the torque);
* ``nominal`` — Table 3;
* ``heavy``   — ``F_c, F_s`` ×10.
Any mapping ``{"sigma0": .., "Fc": ..}`` gives a custom sheet (absolute values, the
rest from Table 3); its ``model`` key selects the friction law (``lugre``, ``dahl``;
default the base's), e.g. ``{"model": "dahl"}`` for a Dahl sheet with Table 3's
``σ0, F_c, σ2``.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

from flutter_env.errors import ParameterError
from flutter_env.model.friction import FRICTION_MODELS, LUGRE_NAMES, TABLE4_RANGES, LuGreParams

DESIGN_FACTORS: dict[str, dict[str, float] | None] = {
    "none": None,
    "light": {"Fc": 0.1, "Fs": 0.1},
    "nominal": {},
    "heavy": {"Fc": 10.0, "Fs": 10.0},
}


def friction_design(design: str | dict, base: LuGreParams | None = None) -> LuGreParams:
    """LuGre parameters of a named or custom friction-sheet design."""
    base = base if base is not None else LuGreParams()
    if isinstance(design, dict):
        design = dict(design)
        model = str(design.pop("model", base.model))
        if model not in FRICTION_MODELS:
            raise ParameterError(f"friction design model must be one of {tuple(FRICTION_MODELS)} "
                                 f"(got {model!r})")
        unknown = set(design) - set(LUGRE_NAMES)
        if unknown:
            raise ParameterError(f"friction design keys must be among {('model', *LUGRE_NAMES)} "
                                 f"(got {sorted(unknown)})")
        p = replace(base, enabled=True, model=model, **{k: float(v) for k, v in design.items()})
        for k in design:
            lo, hi = TABLE4_RANGES[k]
            if not lo <= getattr(p, k) <= hi:
                raise ParameterError(f"friction design {k} must be in Table 4's range [{lo:g}, {hi:g}] "
                                     f"(got {getattr(p, k):g})")
        return p
    if design not in DESIGN_FACTORS:
        raise ParameterError(f"friction design must be one of {tuple(DESIGN_FACTORS)} or a mapping "
                             f"(got {design!r})")
    return _named_design(design, base)


@lru_cache(maxsize=64)
def _named_design(design: str, base: LuGreParams) -> LuGreParams:
    """:func:`friction_design` of a named design (frozen values: cached, drawn at every reset)."""
    factors = DESIGN_FACTORS[design]
    if factors is None:
        return replace(base, enabled=False)
    return replace(base, enabled=True, **{k: getattr(base, k) * f for k, f in factors.items()})
