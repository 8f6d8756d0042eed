#!/usr/bin/python3
"""Simplifies triangle meshes (STL in, binary STL out) with numpy alone.

Vertex clustering with quadric placement (Lindstrom, "Out-of-core
simplification of large polygonal models", SIGGRAPH 2000): the mesh's
bounding box is cut into cubic cells, every vertex of a cell collapses to one,
placed where the summed squared distances to the planes of the cell's
triangles are smallest (so edges and corners stay sharp), and triangles that
lose a corner disappear. The cell size is searched (bisection) so the result
has about --triangles triangles.

  /usr/bin/python3 scripts/simplify_mesh.py IN.STL OUT.stl --triangles 6000
  /usr/bin/python3 scripts/simplify_mesh.py --baxter SHARED/robots/baxter_description data/baxter_meshes

--baxter writes the project's Baxter meshes (data/baxter_meshes/) from
Rethink's baxter_description with the per-mesh budgets of BAXTER_BUDGETS.
Debian 12: python3-numpy is all it needs.
"""
import argparse
import os
import struct
import sys

import numpy as np

# Triangles kept per Baxter visual mesh (the original counts in comments):
# the arms are drawn twice, and a frame must render in under 50 ms on
# Mesa's software rasteriser with shadows.
BAXTER_BUDGETS = {
    "torso/base_link.STL": 9000,        # 69260
    "base/PEDESTAL.STL": 5000,          # 74713
    "head/H0.STL": 2000,                # 5215
    "head/H1.STL": 2000,                # 3486
    "upper_shoulder/S0.STL": 5000,      # 38349
    "lower_shoulder/S1.STL": 2500,      # 6574
    "upper_elbow/E0.STL": 3500,         # 13124
    "lower_elbow/E1.STL": 3000,         # 12004
    "upper_forearm/W0.STL": 4500,       # 26319
    "lower_forearm/W1.STL": 3000,       # 13754
    "wrist/W2.STL": 2500,               # 11330
}


def read_stl(path):
    """Triangles as an (n, 3, 3) float64 array."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * n == len(data):
            rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            return np.frombuffer(data, dtype=rec, count=n, offset=84)["v"].astype(np.float64)
    verts = [list(map(float, line.split()[1:4])) for line in data.decode("ascii", "replace").splitlines()
             if line.strip().startswith("vertex")]
    if not verts or len(verts) % 3:
        raise ValueError(f"{path}: not an STL file")
    return np.array(verts, dtype=np.float64).reshape(-1, 3, 3)


def write_stl(path, tris, header=b"robodance simplify_mesh.py"):
    tris = np.asarray(tris, dtype=np.float64)
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 0, normals / np.maximum(length, 1e-30), 0.0)
    rec = np.zeros(len(tris), dtype=np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
    rec["normal"] = normals
    rec["v"] = tris
    with open(path, "wb") as f:
        f.write(header[:80].ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        f.write(rec.tobytes())


def weld(tris):
    """Shared vertices (exact duplicates merged) and faces indexing them."""
    flat = tris.reshape(-1, 3)
    verts, inverse = np.unique(flat, axis=0, return_inverse=True)
    return verts, inverse.reshape(-1, 3)


def cluster(verts, faces, cell):
    """One vertex per occupied cell of size `cell`, at the quadric optimum."""
    lo = verts.min(axis=0)
    keys = np.floor((verts - lo) / cell).astype(np.int64)
    _, cid = np.unique(keys, axis=0, return_inverse=True)
    cid = cid.reshape(-1)
    k = cid.max() + 1
    # Plane quadrics of the faces (area-weighted), summed per cell of each corner.
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    n = np.cross(b - a, c - a)
    area = np.linalg.norm(n, axis=1)
    ok = area > 0
    nn = np.zeros_like(n)
    nn[ok] = n[ok] / area[ok, None]
    d = -np.einsum("ij,ij->i", nn, a)
    w = area
    A_f = w[:, None, None] * nn[:, :, None] * nn[:, None, :]
    b_f = w[:, None] * nn * d[:, None]
    A = np.zeros((k, 3, 3))
    bvec = np.zeros((k, 3))
    for corner in range(3):
        np.add.at(A, cid[faces[:, corner]], A_f)
        np.add.at(bvec, cid[faces[:, corner]], b_f)
    # The cell's mean vertex, as the fallback and a gentle pull (regularisation).
    count = np.bincount(cid, minlength=k).astype(np.float64)
    mean = np.zeros((k, 3))
    np.add.at(mean, cid, verts)
    mean /= count[:, None]
    scale = np.trace(A, axis1=1, axis2=2) / 3.0
    reg = 1e-2 * np.maximum(scale, 1e-12)
    A_r = A + reg[:, None, None] * np.eye(3)
    rhs = -bvec + reg[:, None] * mean
    pos = np.linalg.solve(A_r, rhs[:, :, None])[:, :, 0]
    # Keep the point inside the box of the vertices it replaces: a corner the
    # planes put further out (nearly parallel planes) would be a spike.
    box_lo = np.full((k, 3), np.inf)
    box_hi = np.full((k, 3), -np.inf)
    np.minimum.at(box_lo, cid, verts)
    np.maximum.at(box_hi, cid, verts)
    pos = np.clip(pos, box_lo, box_hi)
    # Each cell's surface orientation: the summed (area-weighted) normals of its faces.
    normal_sum = np.zeros((k, 3))
    for corner in range(3):
        np.add.at(normal_sum, cid[faces[:, corner]], n)
    new_faces = cid[faces]
    keep = (new_faces[:, 0] != new_faces[:, 1]) & (new_faces[:, 1] != new_faces[:, 2]) & (
        new_faces[:, 0] != new_faces[:, 2])
    new_faces = new_faces[keep]
    # The same triangle twice (either winding) once.
    canon = np.sort(new_faces, axis=1)
    _, first = np.unique(canon, axis=0, return_index=True)
    new_faces = new_faces[np.sort(first)]
    # A triangle folded over by the collapse faces inwards: turn it back (a
    # back face would show as a dark speck).
    fn = np.cross(pos[new_faces[:, 1]] - pos[new_faces[:, 0]], pos[new_faces[:, 2]] - pos[new_faces[:, 0]])
    ref = normal_sum[new_faces[:, 0]] + normal_sum[new_faces[:, 1]] + normal_sum[new_faces[:, 2]]
    flipped = np.einsum("ij,ij->i", fn, ref) < 0
    new_faces[flipped] = new_faces[flipped][:, ::-1]
    return pos, new_faces


def simplify(tris, target):
    verts, faces = weld(tris)
    if len(faces) <= target:
        return tris
    extent = float(np.max(verts.max(axis=0) - verts.min(axis=0)))
    lo_cell, hi_cell = extent * 1e-4, extent * 0.2
    best = None
    for _ in range(24):
        cell = np.sqrt(lo_cell * hi_cell)
        pos, f = cluster(verts, faces, cell)
        if len(f) > target:
            lo_cell = cell
        else:
            hi_cell = cell
            best = (pos, f)
        if best is not None and abs(len(best[1]) - target) < 0.05 * target:
            break
    if best is None:
        best = cluster(verts, faces, hi_cell)
    pos, f = best
    return pos[f]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input", help="an STL file, or with --baxter the baxter_description folder")
    ap.add_argument("output", help="the binary STL to write, or with --baxter the folder")
    ap.add_argument("--triangles", type=int, default=5000, help="about how many triangles to keep")
    ap.add_argument("--baxter", action="store_true", help="all of Baxter's visual meshes, with their budgets")
    args = ap.parse_args()
    jobs = []
    if args.baxter:
        os.makedirs(args.output, exist_ok=True)
        for rel, budget in BAXTER_BUDGETS.items():
            out = os.path.join(args.output, os.path.basename(rel).rsplit(".", 1)[0] + ".stl")
            jobs.append((os.path.join(args.input, "meshes", rel), out, budget))
    else:
        jobs.append((args.input, args.output, args.triangles))
    for src, dst, budget in jobs:
        tris = read_stl(src)
        out = simplify(tris, budget)
        write_stl(dst, out, header=("robodance: " + os.path.basename(src) + " simplified").encode())
        print(f"{os.path.basename(src)}: {len(tris)} -> {len(out)} triangles, {os.path.getsize(dst)} bytes",
              file=sys.stderr)


if __name__ == "__main__":
    main()
