"""A branch-free, vectorisable ``exp`` for non-positive arguments, shared by the engines.

``math.exp`` is a library call that stops LLVM from vectorising the loops around it; this
version (Cody-Waite range reduction, a degree-13 Taylor polynomial, the power of two built
from its bits) inlines into them. Relative error below 1e-15; arguments below ``-708`` give
exactly 0 (the true value is below 3.4e-308); ``exp(0) == 1`` exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e00
# exp(t) for t below this is returned as exactly 0 (true value < 3.4e-308).
EXP_FLOOR = -708.0


@intrinsic
def _int64_bits_as_float64(typingctx, x):
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return sig, codegen


@njit(inline="always", cache=True)
def exp_neg_scalar(t):
    """``exp(t)`` for ``t <= 0`` (inlined into the calling loop, which then vectorises)."""
    tc = max(t, EXP_FLOOR)
    k = math.floor(tc * _INV_LN2 + 0.5)
    r = (tc - k * _LN2_HI) - k * _LN2_LO
    # Taylor polynomial of exp on |r| <= ln(2) / 2 (truncation error < 2e-17), Horner form.
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    scale = _int64_bits_as_float64((np.int64(k) + 1023) << 52)
    return 0.0 if t < EXP_FLOOR else p * scale
