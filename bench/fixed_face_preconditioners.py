"""Preconditioners for CG on a fixed contact face of a surface, prototyped.

A surface's transient steps spend nearly all their CG iterations on a fixed
face, where the default FFT inverse kernel M = [G^-1]_FF gains about 0.27
decades per iteration (issue 12). This script takes the face of a cold elastic
solve, K = [G]_FF on it, and counts the PCG iterations to a residual of 1e-10
(relative, from a random right-hand side) for M and for alternatives:

* the spectrum of M K (ARPACK) and where its largest eigenvectors lie;
* deflation by the exactly computed largest eigenvectors (the best any
  recycled-Krylov scheme could do with that many vectors);
* the exact Schur complement (K^-1 = A_FF - A_FN A_NN^-1 A_NF, A = G^-1) with
  A truncated to R cells (a square, or the axes where its stencil is largest)
  and A_NN solved exactly (sparse LU) on the band of non-contact points within
  R of the face, by its diagonal, or by exact solves in square tiles;
* exact dense solves on the small clusters, the FFT inverse kernel on the rest;
* the boundary rows of M scaled, and M weighted by a power of the distance
  to the face's edge;
* the residual extended past the face before the inverse kernel, E' G^-1 E.

All in numpy/scipy on the package's kernel (the same coefficients as
Kernel: 2 (1 - nu^2) / |q| times the element sinc). Output:
bench/results/fixed_face_preconditioners.txt.

    python bench/fixed_face_preconditioners.py [--side 128] [--radius 3]
        [--paper] [--spectrum-only]

--paper takes the paper's statistics at 8 points per shortest wavelength
(|k| = 4..side/8, compare.py's growth rows) instead of the one refined surface;
--spectrum-only stops after the spectrum (how its largest eigenvalue grows
with the grid: a few seconds a side).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import scipy.sparse as sparse
from scipy import ndimage
from scipy.sparse.linalg import LinearOperator, eigs, splu

import viscorough as vr


def pcg(apply_k, apply_m, rhs, tol=1e-10, max_iterations=500, deflation=None):
    """Iterations of (deflated) preconditioned CG to ||r|| <= tol ||b||."""
    if deflation is not None and deflation.shape[1]:
        kw = np.column_stack([apply_k(w) for w in deflation.T])
        coarse = np.linalg.inv(deflation.T @ kw)
        project = lambda z: z - deflation @ (coarse @ (kw.T @ z))  # noqa: E731
        x = deflation @ (coarse @ (deflation.T @ rhs))
    else:
        project = lambda z: z  # noqa: E731
        x = np.zeros_like(rhs)
    r = rhs - apply_k(x)
    z = project(apply_m(r))
    d = z.copy()
    rz = r @ z
    scale = np.linalg.norm(rhs)
    for iteration in range(1, max_iterations + 1):
        kd = apply_k(d)
        alpha = rz / (d @ kd)
        x += alpha * d
        r -= alpha * kd
        if np.linalg.norm(r) <= tol * scale:
            return iteration
        z = project(apply_m(r))
        rz_new = r @ z
        d = z + rz_new / rz * d
        rz = rz_new
    return max_iterations


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=128)
    parser.add_argument("--radius", type=int, default=3,
                        help="cells of G^-1 kept in the Schur correction")
    parser.add_argument("--paper", action="store_true",
                        help="the paper's statistics (|k| = 4..side/8) instead of "
                             "the one refined surface")
    parser.add_argument("--spectrum-only", action="store_true")
    args = parser.parse_args(argv)
    n = args.side
    # compare.py's surface (|k| = 4..32, H = 0.6), n / 32 points on its shortest
    # wavelength; or its paper-statistics family, 8 points on it.
    scales, points = (n // 32, 8) if args.paper else (8, n // 32)
    surface = vr.self_affine_surface(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=scales,
                                     points_per_min_wavelength=points, seed=1)
    solution = vr.elastic_contact(surface, 1e6, 0.5, separation=0.35 * surface.h_rms)
    face = (solution.pressure > 0).ravel()
    inside, outside = np.flatnonzero(face), np.flatnonzero(~face)
    spacing = surface.size[0] / n
    q1 = 2 * np.pi * np.fft.fftfreq(n, d=spacing)
    q2 = 2 * np.pi * np.fft.rfftfreq(n, d=spacing)
    qx, qy = np.meshgrid(q1, q2, indexing="ij")
    magnitude = np.hypot(qx, qy)
    sinc = np.sinc(qx * spacing / (2 * np.pi)) * np.sinc(qy * spacing / (2 * np.pi))
    kernel = np.zeros_like(magnitude)
    nonzero = magnitude > 0
    kernel[nonzero] = 2 * 0.75 / magnitude[nonzero] * sinc[nonzero]
    inverse = np.zeros_like(magnitude)
    inverse[nonzero] = 1.0 / kernel[nonzero]
    # The mean mode takes the longest wavelength's value, as the core does.
    inverse.flat[0] = inverse.flat[np.argmin(np.where(magnitude > 0, magnitude, np.inf))]

    def full(x):
        out = np.zeros(n * n)
        out[inside] = x
        return out

    def spectral(field, multiplier):
        return np.fft.irfft2(np.fft.rfft2(field.reshape(n, n)) * multiplier,
                             s=(n, n)).ravel()

    def apply_k(x):
        return spectral(full(x), kernel)[inside]

    def apply_m(x):
        return spectral(full(x), inverse)[inside]

    m = inside.size
    rhs = np.random.default_rng(0).standard_normal(m)
    print(f"side {n}: a face of {m} points (contact {face.mean():.3f}) from a cold "
          f"solve ({solution.iterations} iterations); PCG to 1e-10 from a random "
          "right-hand side")
    baseline = pcg(apply_k, apply_m, rhs)
    print(f"  FFT inverse kernel on the face (the default):        {baseline}")

    operator = LinearOperator((m, m), matvec=lambda x: apply_m(apply_k(x)), dtype=float)
    values, vectors = eigs(operator, k=60, which="LR", tol=1e-8)
    order = np.argsort(-values.real)
    values, vectors = values.real[order], vectors.real[:, order]
    smallest = eigs(operator, k=1, which="SR", tol=1e-6, maxiter=100000,
                    return_eigenvectors=False).real
    image = face.reshape(n, n)
    open_neighbours = sum(~np.roll(image, shift, axis)
                          for axis in (0, 1) for shift in (1, -1)).ravel()[inside]
    boundary = open_neighbours > 0
    weights = vectors[:, :12] ** 2
    weights /= weights.sum(axis=0)
    print(f"  spectrum of M K: smallest {smallest[0]:.3f}, largest "
          f"{', '.join(f'{v:.2f}' for v in values[:8])}; 20th {values[19]:.2f}, 40th "
          f"{values[39]:.2f}, 60th {values[59]:.2f}")
    print(f"  the 12 largest eigenvectors: {weights[boundary].sum(axis=0).min():.3f} to "
          f"{weights[boundary].sum(axis=0).max():.3f} of their weight on boundary points "
          f"({boundary.mean():.3f} of the face), participation "
          f"{(1 / (weights ** 2).sum(axis=0)).min():.0f} to "
          f"{(1 / (weights ** 2).sum(axis=0)).max():.0f} points")
    if args.spectrum_only:
        return 0
    for count in (5, 20, 40, 60):
        print(f"  deflating the {count:>2} largest eigenvectors:                  "
              f"{pcg(apply_k, apply_m, rhs, deflation=vectors[:, :count])}")

    stencil = np.fft.irfft2(inverse, s=(n, n))
    index = np.arange(n * n).reshape(n, n)
    coordinates = np.array(np.unravel_index(np.arange(n * n), (n, n))).T

    def tile_solver(band, band_matrix, tile):
        # A_NN^-1 by exact inverses on the band's points in each tile x tile
        # square of cells: the band solve without the band's long coupling.
        tiles = ((coordinates[band, 0] // tile) * (n // tile)
                 + coordinates[band, 1] // tile)
        rows_of = band_matrix.tocsr()
        blocks = [(members, np.linalg.inv(rows_of[members][:, members].toarray()))
                  for members in (np.flatnonzero(tiles == t) for t in np.unique(tiles))]

        def solve(v):
            out = np.zeros_like(v)
            for members, block_inverse in blocks:
                out[members] = block_inverse @ v[members]
            return out
        return solve

    # The stencil of G^-1 is largest along the grid's axes (the element sinc):
    # "axes" keeps only those entries and the four diagonal neighbours.
    for radius, shape in [(r, "square") for r in sorted({1, 2, args.radius, 5})] + [
            (3, "axes"), (5, "axes")]:
        rows, columns, entries = [], [], []
        for di in range(-radius, radius + 1):
            for dj in range(-radius, radius + 1):
                if di == 0 and dj == 0:
                    continue
                if shape == "axes" and di != 0 and dj != 0 and abs(di) + abs(dj) > 2:
                    continue
                rows.append(index.ravel())
                columns.append(np.roll(index, (-di, -dj), axis=(0, 1)).ravel())
                entries.append(np.full(n * n, stencil[di % n, dj % n]))
        coupling = sparse.csr_matrix(
            (np.concatenate(entries), (np.concatenate(rows), np.concatenate(columns))),
            shape=(n * n, n * n))
        face_to_open = coupling[inside][:, outside]
        band = outside[np.asarray(abs(face_to_open).sum(axis=0)).ravel() > 0]
        band_matrix = (coupling[band][:, band]
                       + sparse.identity(band.size) * stencil[0, 0]).tocsc()
        face_to_band = coupling[inside][:, band]
        solve = splu(band_matrix).solve
        exact = pcg(apply_k, lambda x: apply_m(x) - face_to_band @ solve(face_to_band.T @ x),
                    rhs)
        diagonal = pcg(apply_k, lambda x: apply_m(x) - face_to_band @ (
            face_to_band.T @ x) / stencil[0, 0], rhs)
        tiled = []
        for tile in (4, 16):
            solve_tiles = tile_solver(band, band_matrix, tile)
            tiled.append(pcg(apply_k, lambda x: apply_m(x) - face_to_band @ solve_tiles(
                face_to_band.T @ x), rhs))
        print(f"  Schur correction, G^-1 to {radius} cells ({shape}), band of "
              f"{band.size:>5} points, {face_to_band.nnz:>6} couplings: exact {exact}, "
              f"diagonal {diagonal}, tiles of 4 / 16 cells {tiled[0]} / {tiled[1]}")

    labels, _ = ndimage.label(image)
    # Periodic: merge labels that meet across the edges.
    parent = np.arange(labels.max() + 1)

    def root(label):
        while parent[label] != label:
            parent[label] = parent[parent[label]]
            label = parent[label]
        return label

    for edge_a, edge_b in ((labels[:, 0], labels[:, -1]), (labels[0, :], labels[-1, :])):
        for a, b in zip(edge_a, edge_b):
            if a and b:
                parent[root(a)] = root(b)
    labels = np.vectorize(root)(labels).ravel()
    cluster_labels, sizes = np.unique(labels[labels > 0], return_counts=True)
    influence = spectral(np.eye(1, n * n, 0).ravel(), kernel)
    position = np.full(n * n, -1)
    position[inside] = np.arange(m)
    for limit in (16, 64, 256, 1024):
        blocks, rest = [], np.ones(m, dtype=bool)
        for label in cluster_labels[sizes <= limit]:
            points = np.flatnonzero(labels == label)
            offsets = (coordinates[points][:, None, :] - coordinates[points][None]) % n
            local = position[points]
            rest[local] = False
            blocks.append((local, np.linalg.inv(influence[offsets[..., 0] * n
                                                          + offsets[..., 1]])))

        def apply_local(x, blocks=blocks, rest=rest):
            out = np.zeros_like(x)
            field = np.zeros(n * n)
            field[inside[rest]] = x[rest]
            out[rest] = spectral(field, inverse)[inside[rest]]
            for local, block_inverse in blocks:
                out[local] = block_inverse @ x[local]
            return out

        print(f"  exact solves on clusters of <= {limit:>4} points "
              f"({(sizes <= limit).sum():>3} of {sizes.size}): {pcg(apply_k, apply_local, rhs)}")
    for factor in (1.25, 0.9, 0.7, 0.5):
        scale = np.where(boundary, factor, 1.0)
        print(f"  boundary rows of M scaled by {factor}:                    "
              f"{pcg(apply_k, lambda x: scale * apply_m(scale * x), rhs)}")
    # D M D with D = (distance to the nearest open cell)^alpha, periodic: the
    # weights that operator preconditioning on screens puts at the edges.
    distance = ndimage.distance_transform_edt(np.tile(image, (3, 3)))[n:2 * n, n:2 * n]
    distance = distance.ravel()[inside]
    for alpha in (-0.25, 0.1, 0.25):
        weight = distance ** alpha
        weight /= np.exp(np.log(weight).mean())
        print(f"  D M D, D = distance to the edge^{alpha:<5}:             "
              f"{pcg(apply_k, lambda x: weight * apply_m(weight * x), rhs)}")

    # E' G^-1 E: the residual extended past the face before the inverse
    # kernel, E r = r on the face and, at a point off it within R cells,
    # theta sum over its face points y within R of r_y / |x - y|^2 (cells):
    # the displacement off the face is not zero, as [G^-1]_FF assumes.
    for radius, theta in ((1, 0.3), (2, 0.2), (3, 0.15)):
        rows, columns, entries = [inside], [np.arange(m)], [np.ones(m)]
        for di in range(-radius, radius + 1):
            for dj in range(-radius, radius + 1):
                distance2 = di * di + dj * dj
                if distance2 == 0 or distance2 > radius * radius:
                    continue
                source = np.roll(index, (-di, -dj), axis=(0, 1)).ravel()
                target = np.flatnonzero(~face & face[source])
                rows.append(target)
                columns.append(position[source[target]])
                entries.append(np.full(target.size, theta / distance2))
        extension = sparse.csr_matrix(
            (np.concatenate(entries), (np.concatenate(rows), np.concatenate(columns))),
            shape=(n * n, m))
        transpose = extension.T.tocsr()

        def extended(x, extension=extension, transpose=transpose):
            return transpose @ spectral(extension @ x, inverse)

        print(f"  extended past the face, R = {radius}, theta = {theta}, "
              f"{extension.nnz - m:>5} off-face entries: "
              f"{pcg(apply_k, extended, rhs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
