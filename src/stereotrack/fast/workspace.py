"""The scratch array of one compiled control cycle, and where its outputs are.

A cycle allocates nothing: every intermediate lives in one 2-D float64 array ``work`` of shape
``work_shape(n)``, carved into row blocks by :func:`views` (inlined, no reshape, and no
atomic reference counting of the views: together these cost more than the arithmetic).
Row 0 holds the cycle's scalar outputs:

    work[0, OUT_STATUS]      ControlStatus code (STATUS_OK, ...), as a float
    work[0, OUT_ANGLE]       angle between view axis and line of sight (rad, nan if none)
    work[0, OUT_DISTANCE]    camera-target distance (m)
    work[0, OUT_SCALE]       the speed limit's factor (<= 1)
    work[0, OUT_AT_LIMIT]    joints held at their range boundary
    work[0, OUT_M]           rows of the task error (0 when held)
    work[0, OUT_ERROR:+3]    the task error Psi (first m values)

Status codes are the positions of :class:`~stereotrack.controller.ControlStatus` members
(the simulator's ``STATUS_CODES``).
"""

from __future__ import annotations

from numba.core import cgutils
from numba.extending import intrinsic

from stereotrack.fast.jit import inline_kernel

__all__ = ["OUT_SIZE", "borrowed", "views", "work_shape"]

OUT_STATUS, OUT_ANGLE, OUT_DISTANCE, OUT_SCALE, OUT_AT_LIMIT, OUT_M, OUT_ERROR = 0, 1, 2, 3, 4, 5, 6
OUT_SIZE = 9

STATUS_OK, STATUS_DAMPED, STATUS_TARGET_AT_CAMERA, STATUS_TASK_UNDEFINED = 0, 1, 2, 3


def work_shape(n: int) -> tuple[int, int]:
    """Shape of the scratch array for an n-joint robot."""
    return 5 * n + 52, max(n, OUT_SIZE)


@intrinsic
def borrowed(typingctx, arr):  # noqa: ANN001, ANN202 (a numba intrinsic)
    """The same array without its memory owner: views of it skip the atomic reference counts.

    Safe as long as the original outlives the views, as an argument of the running kernel does.
    """

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        src = context.make_array(signature.args[0])(context, builder, value=args[0])
        dst = context.make_array(signature.return_type)(context, builder)
        for name in ("parent", "nitems", "itemsize", "data", "shape", "strides"):
            setattr(dst, name, getattr(src, name))
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        return dst._getvalue()

    return arr(arr), codegen


@inline_kernel
def views(work, n):
    """The named views of ``work`` (shapes in the comments; m <= 3 task rows)."""
    work = borrowed(work)
    x = work[1, :3]                       # camera centre
    R = work[2:5, :3]                     # R_world_camera
    J = work[5:11, :n]                    # [Jv; Jw], world
    o = 11
    Rj = work[o:o + 3 * n, :3]            # joint i's rotation: rows 3i .. 3i + 2
    o += 3 * n
    pj = work[o:o + n, :3]                # joint origins
    o += n
    aj = work[o:o + n, :3]                # joint axes (world)
    o += n
    y = work[o, :3]                       # line of sight, camera coordinates
    u = work[o + 1, :3]                   # line of sight, world
    dy_dq = work[o + 2:o + 5, :n]
    dy_dp = work[o + 5:o + 8, :3]
    psi = work[o + 8, :3]                 # task error
    Jt = work[o + 9:o + 12, :n]           # task Jacobian (first m rows)
    TJ = work[o + 12:o + 15, :3]          # dPsi/dp
    r = work[o + 15, :3]                  # -Kp Psi - P
    F = work[o + 16, :n]                  # null-space force
    lo = work[o + 17, :n]                 # speed bounds from the joint range
    hi = work[o + 18, :n]
    sw = work[o + 19, :n]                 # W^-1/2, 0 for a held joint
    q_fixed = work[o + 20, :n]            # speeds of the held joints
    Jd = work[o + 21:o + 24, :n]          # damped J+, transposed (m x n)
    J0 = work[o + 24:o + 27, :n]          # undamped J+, transposed
    Js = work[o + 27:o + 30, :n]          # SVD: Jt W^-1/2, rows orthogonalized
    V = work[o + 30:o + 33, :3]           # SVD: rotations
    sig = work[o + 33, :3]                # SVD: singular values
    tmp = work[o + 34, :3]                # small temporaries
    tmp2 = work[o + 35, :3]
    return (x, R, J, Rj, pj, aj, y, u, dy_dq, dy_dp, psi, Jt, TJ, r, F, lo, hi, sw, q_fixed,
            Jd, J0, Js, V, sig, tmp, tmp2)
