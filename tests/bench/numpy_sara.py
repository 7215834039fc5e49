"""SARA in numpy, the reference that issue 14's first target is stated against ("30x numpy").

Poses and solve, vectorised over the frames as a numpy user would write them (no Python loop
over frames): each segment's pose by the Kabsch/SVD fit of its centred markers to the first
frame's centred markers (one batched np.linalg.svd over the frames' 3x3 matrices), then SARA's
normal equations (Ehrig et al. 2007, Eq. 2: [R_i  -S_i] (c1; c2) = d_i - t_i, summed as the 6x6
system A^T A, whose near-null right singular vector is the axis direction in both frames) and
their minimum-norm solution in the other five directions. No gaps, no mean-shape passes, no
residuals, rigidity statistics or copies: the work of jointfit's sara-lean loop.

usage: python3 numpy_sara.py XYZ_FILE FRAMES MARKERS REF_INDICES MOV_INDICES [REPEATS]
  XYZ_FILE: float64, frames x markers x 3 (mm), as jointfit's Trial::xyz; indices comma-separated.
Prints one JSON line: {"bench": "sara-numpy", "impl": "numpy", "frames": F, "median_s": t, ...,
"axis_ref": [point, direction]} so that the caller can check it found the same axis.
"""
import json
import sys
import time

import numpy as np


def poses(markers):
    """Rotations (F, 3, 3), local -> lab, and translations (F, 3) of one cluster (F, K, 3)."""
    centroid = markers.mean(axis=1)
    centred = markers - centroid[:, None, :]
    shape = centred[0]  # local coordinates: the first frame's centred markers
    h = np.einsum('kc,fkd->fcd', shape, centred)  # sum_k a_k b_k^T per frame
    u, _, vt = np.linalg.svd(h)
    v = np.transpose(vt, (0, 2, 1))
    ut = np.transpose(u, (0, 2, 1))
    sign = np.sign(np.linalg.det(v @ ut))
    v[:, :, 2] *= sign[:, None]
    return v @ ut, centroid  # b_k - c = R a_k


def sara(xyz, ref, mov):
    r, t = poses(xyz[:, ref, :])
    s, d = poses(xyz[:, mov, :])
    n = xyz.shape[0]
    rts = np.einsum('fji,fjk->ik', r, s)  # sum R_i^T S_i
    a = np.empty((6, 6))
    a[:3, :3] = n * np.eye(3)
    a[3:, 3:] = n * np.eye(3)
    a[:3, 3:] = -rts
    a[3:, :3] = -rts.T
    dt = d - t
    b = np.concatenate([np.einsum('fji,fj->i', r, dt), -np.einsum('fji,fj->i', s, dt)])
    u, sv, vt = np.linalg.svd(a)
    # Minimum-norm solution without the weakest direction (the axis, sigma_6).
    x = vt[:5].T @ ((u[:, :5].T @ b) / sv[:5])
    direction = vt[5, :3] / np.linalg.norm(vt[5, :3])
    return x[:3], direction


def main():
    path, frames, markers = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    ref = [int(i) for i in sys.argv[4].split(',')]
    mov = [int(i) for i in sys.argv[5].split(',')]
    repeats = int(sys.argv[6]) if len(sys.argv) > 6 else 5
    xyz = np.fromfile(path, dtype=np.float64).reshape(frames, markers, 3)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        point, direction = sara(xyz, ref, mov)
        times.append(time.perf_counter() - t0)
    times.sort()
    print(json.dumps({
        'bench': 'sara-numpy', 'impl': 'numpy', 'frames': frames, 'median_s': times[len(times) // 2],
        'fastest_s': times[0], 'numpy': np.__version__,
        'axis_ref': [point.tolist(), direction.tolist()],
    }))


if __name__ == '__main__':
    main()
