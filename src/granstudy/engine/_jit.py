"""The one place where numba options are set.

``cache=True`` writes compiled kernels next to the sources so that a new process
loads them instead of compiling.  No ``fastmath``: the packing must be bitwise
reproducible, and reassociated sums would make it depend on the compiler's mood.
"""

import numba

jit = numba.njit(cache=True, nogil=True, boundscheck=False, fastmath=False)
