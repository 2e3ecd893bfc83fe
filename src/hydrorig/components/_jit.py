"""The one place that decides how component functions are compiled.

``jit`` compiles a function (cached on disk).  ``jit_inline`` also inlines it into its
callers at numba-IR level: hot functions that take arrays are inlined so that a call does
not pay reference counting on its array arguments (measured: ~60 ns per right-hand side
otherwise, against a 5 ms budget for 160k evaluations).
"""

from numba import njit

jit = njit(cache=True, nogil=True)
jit_inline = njit(cache=True, nogil=True, inline="always")
#: scalar-only functions (the components' equations): compiled once each and inlined by LLVM,
#: not by numba's IR inliner, which re-types a callee at every call site (measured: the cold
#: compile of a circuit's loop 15.6 s -> see docs/circuits.md)
jit_scalar = njit(cache=True, nogil=True)
