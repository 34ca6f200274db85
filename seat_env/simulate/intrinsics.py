"""numba machinery of the step kernels: arrays without reference counting, an
atomic counter for work sharing, and a dispatcher's compiled entry point."""

from __future__ import annotations

import numba
from numba.core import cgutils, types
from numba.extending import intrinsic


@intrinsic
def borrowed(typingctx, arr):
    """``arr`` without its memory's reference count: views taken of it cost no
    atomic increments and decrements (on the env step's hot path, and on a cache
    line that two threads would fight over). Only for arrays that outlive every
    use of the result: the caller's own arguments, within the call. Not for a 1-D
    array that a ``prange`` body writes to: numba's parallel lowering loses those
    writes."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, args[0])
        dst = context.make_array(sig.return_type)(context, builder)
        for field in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(dst, field, getattr(src, field))
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        return dst._getvalue()

    return arr(arr), codegen


@intrinsic
def fetch_add(typingctx, arr, index, value):
    """Atomically ``arr[index] += value`` (1-D int64 ``arr``, relaxed order);
    returns the value before."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and arr.ndim == 1):
        return None
    sig = types.int64(arr, types.intp, types.int64)

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, sig.args[0], ary, [args[1]])
        return builder.atomic_rmw("add", ptr, args[2], "monotonic")

    return sig, codegen


def compiled_for(dispatcher, *args):
    """The compiled version of the jitted ``dispatcher`` for exactly the types of
    ``args``, callable without numba's per-call type resolution (a large share of
    a short step's call). Only for arguments of those very types (the caller's own
    buffers): it does not check them. The dispatcher itself where numba does not
    expose that version."""
    try:
        entry = dispatcher.compile(tuple(numba.typeof(a) for a in args))
    except (AttributeError, TypeError, ValueError, NotImplementedError):
        return dispatcher
    return entry if callable(entry) else dispatcher
