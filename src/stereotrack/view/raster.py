"""A z-buffered triangle rasterizer for the simulated camera image (numba, CPU).

Input triangles are in the sensor frame of :mod:`stereotrack.view.pinhole` (X right, Y down,
Z forward, metres). Each triangle is clipped against the near plane Z = near (a triangle
partly behind the camera becomes one or two triangles), projected with

    u = f X / Z + c_u,   v = f Y / Z + c_v,

and filled over the pixel centres it covers (ties on a shared edge go to both, the depth
test keeps one). Depth is interpolated as 1/Z, which is affine in the image, and the nearest
surface wins.

Shading is flat and two-sided, from a headlight at the camera and a sky light from above:

    c = rgb (ambient + k_head |n . d| + k_sky |n . up|),   k_head + k_sky = 1 - ambient,

n the triangle's unit normal, d the unit direction from the camera to its centroid, ``up`` the
world's z axis in the sensor frame; |.| so that both faces are lit (meshes need not be closed
or consistently wound). Degenerate (zero-area) triangles are skipped.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["rasterize"]


@numba.njit(cache=True, nogil=True)
def _fill(image, inv_depth, u, v, w, rgb):  # noqa: ANN001, ANN202
    """Fill one projected triangle (u, v pixel coordinates, w = 1/Z at its corners)."""
    H, W = inv_depth.shape
    area = (u[1] - u[0]) * (v[2] - v[0]) - (u[2] - u[0]) * (v[1] - v[0])
    if abs(area) < 1e-12:
        return
    j0 = max(int(np.ceil(min(u[0], u[1], u[2]))), 0)
    j1 = min(int(np.floor(max(u[0], u[1], u[2]))), W - 1)
    i0 = max(int(np.ceil(min(v[0], v[1], v[2]))), 0)
    i1 = min(int(np.floor(max(v[0], v[1], v[2]))), H - 1)
    inv_area = 1.0 / area
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            b0 = ((u[1] - j) * (v[2] - i) - (u[2] - j) * (v[1] - i)) * inv_area
            b1 = ((u[2] - j) * (v[0] - i) - (u[0] - j) * (v[2] - i)) * inv_area
            b2 = 1.0 - b0 - b1
            if b0 < 0.0 or b1 < 0.0 or b2 < 0.0:
                continue
            z_inv = b0 * w[0] + b1 * w[1] + b2 * w[2]
            if z_inv > inv_depth[i, j]:
                inv_depth[i, j] = z_inv
                image[i, j, 0] = rgb[0]
                image[i, j, 1] = rgb[1]
                image[i, j, 2] = rgb[2]


@numba.njit(cache=True, nogil=True)
def _rasterize(image, inv_depth, tris, colours, f, cu, cv, near, ambient, k_head, up):  # noqa: ANN001, ANN202, E501
    poly = np.empty((4, 3))
    u = np.empty(3)
    v = np.empty(3)
    w = np.empty(3)
    rgb = np.empty(3, dtype=np.uint8)
    for t in range(tris.shape[0]):
        a = tris[t, 0]
        b = tris[t, 1]
        c = tris[t, 2]
        if a[2] < near and b[2] < near and c[2] < near:
            continue
        # shading: |n . d|, n = (b - a) x (c - a), d = centroid
        e1x, e1y, e1z = b[0] - a[0], b[1] - a[1], b[2] - a[2]
        e2x, e2y, e2z = c[0] - a[0], c[1] - a[1], c[2] - a[2]
        nx = e1y * e2z - e1z * e2y
        ny = e1z * e2x - e1x * e2z
        nz = e1x * e2y - e1y * e2x
        nn = np.sqrt(nx * nx + ny * ny + nz * nz)
        if nn < 1e-15:
            continue
        dx = (a[0] + b[0] + c[0]) / 3.0
        dy = (a[1] + b[1] + c[1]) / 3.0
        dz = (a[2] + b[2] + c[2]) / 3.0
        dd = np.sqrt(dx * dx + dy * dy + dz * dz)
        head = abs(nx * dx + ny * dy + nz * dz) / (nn * dd) if dd > 0 else 1.0
        sky = abs(nx * up[0] + ny * up[1] + nz * up[2]) / nn
        shade = ambient + k_head * head + (1.0 - ambient - k_head) * sky
        for k in range(3):
            rgb[k] = np.uint8(min(255.0, colours[t, k] * shade))
        # clip against Z = near (Sutherland-Hodgman, one plane): 3 or 4 corners
        n = 0
        for k in range(3):
            p = tris[t, k]
            q = tris[t, (k + 1) % 3]
            p_in = p[2] >= near
            q_in = q[2] >= near
            if p_in:
                poly[n] = p
                n += 1
            if p_in != q_in:
                s = (near - p[2]) / (q[2] - p[2])
                poly[n] = p + s * (q - p)
                n += 1
        for k in range(1, n - 1):
            for m, idx in enumerate((0, k, k + 1)):
                z = poly[idx, 2]
                w[m] = 1.0 / z
                u[m] = f * poly[idx, 0] / z + cu
                v[m] = f * poly[idx, 1] / z + cv
            _fill(image, inv_depth, u, v, w, rgb)


def rasterize(
    image: np.ndarray,
    inv_depth: np.ndarray,
    tris_image_m: np.ndarray,
    colours_rgb: np.ndarray,
    focal_px: float,
    centre_px: tuple[float, float],
    near_m: float,
    up_image: np.ndarray,
    ambient: float = 0.3,
    headlight: float = 0.45,
) -> None:
    """Draw triangles into ``image`` (H, W, 3 uint8) with the depth buffer ``inv_depth``.

    Args:
        image: the picture so far (the background), modified in place.
        inv_depth: (H, W) float64 1/Z of what is drawn (0 where nothing is), in place.
        tris_image_m: (F, 3, 3) triangle corners in the sensor frame.
        colours_rgb: (F, 3) float64 colours 0-255, before shading.
        focal_px, centre_px, near_m: the pinhole (see :class:`PinholeCamera`).
        up_image: the world's up direction in the sensor frame (unit).
        ambient, headlight: shares of the ambient and head light; the sky light has the rest.
    """
    if tris_image_m.shape[0] == 0:
        return
    _rasterize(image, inv_depth, np.ascontiguousarray(tris_image_m, dtype=np.float64),
               np.ascontiguousarray(colours_rgb, dtype=np.float64), float(focal_px),
               float(centre_px[0]), float(centre_px[1]), float(near_m), float(ambient),
               float(headlight), np.ascontiguousarray(up_image, dtype=np.float64))
