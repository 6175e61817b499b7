"""Grid convergence of the CFD: observed order, Richardson extrapolation, the Grid Convergence
Index of Celik et al. (2008, J. Fluids Eng. 130:078001, "Procedure for estimation and reporting
of uncertainty due to discretization in CFD applications"), and each level's own uncertainty.
"""

from __future__ import annotations

import math


def grid_convergence(h, phi, safety_factor: float, fallback_safety_factor: float,
                     max_iterations: int = 200) -> dict:
    """Three-grid study: ``h`` = (h1, h2, h3) representative sizes from fine to coarse, ``phi``
    the solutions on them. Celik et al. (2008), steps 3-5:

        eps32 = phi3 - phi2, eps21 = phi2 - phi1, s = sign(eps32 / eps21)
        p = |ln|eps32/eps21| + q(p)| / ln r21,  q(p) = ln((r21^p - s) / (r32^p - s))
        phi_ext = (r21^p phi1 - phi2) / (r21^p - 1),  GCI_fine = Fs e_a / (r21^p - 1)

    ``convergence`` is monotonic (0 < eps21/eps32 < 1), oscillatory (< 0) or divergent; for the
    last two no order is defined and the GCI falls back to ``fallback_safety_factor`` (Roache
    1998: 3) on the difference of the two finest grids, so the uncertainty is still reported,
    flagged. ``safety_factor`` is Fs of the monotonic case (Celik et al.: 1.25).
    """
    h1, h2, h3 = (float(v) for v in h)
    f1, f2, f3 = (float(v) for v in phi)
    r21, r32 = h2 / h1, h3 / h2
    eps21, eps32 = f2 - f1, f3 - f2
    e_a = abs(eps21 / f1) if f1 != 0 else math.inf
    result = {"r21": r21, "r32": r32, "phi_fine": f1, "phi_medium": f2, "phi_coarse": f3,
              "approx_relative_error": e_a}
    if eps21 == 0 and eps32 == 0:
        return {**result, "convergence": "exact", "observed_order": math.inf,
                "extrapolated": f1, "gci_fine": 0.0}
    ratio = eps21 / eps32 if eps32 != 0 else math.inf
    if not 0 < ratio < 1:
        kind = "oscillatory" if ratio < 0 else "divergent"
        return {**result, "convergence": kind, "observed_order": None, "extrapolated": None,
                "gci_fine": fallback_safety_factor * e_a}
    s = 1.0
    p = abs(math.log(abs(eps32 / eps21))) / math.log(r21)
    for _ in range(max_iterations):
        q = math.log((r21**p - s) / (r32**p - s))
        p_new = abs(math.log(abs(eps32 / eps21)) + q) / math.log(r21)
        if abs(p_new - p) < 1e-10:
            p = p_new
            break
        p = p_new
    rp = r21**p
    return {**result, "convergence": "monotonic", "observed_order": p,
            "extrapolated": (rp * f1 - f2) / (rp - 1),
            "gci_fine": safety_factor * e_a / (rp - 1)}



LEVELS_FINE_TO_COARSE = ("fine", "medium", "small")


def level_uncertainties(result: dict, safety_factor: float, fallback_safety_factor: float,
                        scale: float | None = None) -> dict[str, float]:
    """Estimated discretization error of each level's value, from a three-grid ``result`` of
    :func:`grid_convergence` (values fine, medium, coarse = small):

    - with an observed order: Fs |phi_level - phi_ext|, Fs = ``safety_factor``;
    - without one (oscillatory, divergent): Fs3 |phi_level - phi_next_finer| for medium and
      small, and Fs3 |phi_fine - phi_medium| for fine (the GCI fallback on the two finest
      grids, Roache 1998), Fs3 = ``fallback_safety_factor``.

    Relative to |phi_ext| (or |phi_level| without one), or in units of ``scale`` when given
    (the separation point in minimum gaps).
    """
    phi = {"fine": result["phi_fine"], "medium": result["phi_medium"],
           "small": result["phi_coarse"]}
    ext = result.get("extrapolated")
    out = {}
    for level in LEVELS_FINE_TO_COARSE:
        if ext is not None:
            error, reference = safety_factor * abs(phi[level] - ext), ext
        else:
            finer = {"fine": "medium", "medium": "fine", "small": "medium"}[level]
            error = fallback_safety_factor * abs(phi[level] - phi[finer])
            reference = phi[level]
        out[level] = error / scale if scale else error / abs(reference) if reference else \
            float("inf")
    return out
