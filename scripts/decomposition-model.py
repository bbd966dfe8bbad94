#!/usr/bin/env python3
"""The strong-scaling model of docs/performance.md ("One run over MPI ranks"): the parallel
efficiency of a decomposed run at 16, 64 and 256 ranks, on slabs and on the grid that
`Simulation::decompose` chooses (the fewest ghosts per rank), from the one-thread cost per
particle measured here and a cluster's network.

    python3 scripts/decomposition-model.py
"""
import math

# Per system: density n, halo h = rc + skin, the measured one-thread cost per local particle
# t_c (seconds; docs/performance.md), words per ghost w (positions and velocities, plus the
# predicted velocities under Groot-Warren in 3D).
SYSTEMS = {2: (9, 1.38, 0.5e-6, 4), 3: (3, 1.0, 0.41e-6, 9)}
ALPHA = 2e-6  # latency per message, seconds
BETA = 1 / 10e9  # seconds per byte (10 GB/s)


def grids(ranks, dim, slabs_only):
    """Every grid of `ranks` sub-boxes (slabs: only the last axis cut)."""
    for x in range(1, ranks + 1):
        for y in range(1, ranks // x + 1):
            if ranks % (x * y):
                continue
            shape = (x, y, ranks // (x * y))[:dim]
            if math.prod(shape) != ranks:
                continue
            if slabs_only and any(c > 1 for c in shape[:-1]):
                continue
            yield shape


def efficiency(particles, dim, ranks, slabs_only):
    """`N t_c / (P T(P))` on the grid with the fewest ghosts, and that grid; None if none fits.

    T(P) = (N/P + G) t_c + m alpha + 8 w G beta + 3 alpha log2 P: the owned and ghost
    particles' compute, m messages a step (one per neighbor along each cut axis) carrying the
    ghosts, and three one-word reductions."""
    n, h, t_c, w = SYSTEMS[dim]
    edge = (particles / n) ** (1 / dim)
    best = None
    for shape in grids(ranks, dim, slabs_only):
        sub = [edge / c for c in shape]
        if any(c > 1 and s < h for c, s in zip(shape, sub)):
            continue
        grown = math.prod(s + (2 * h if c > 1 else 0) for c, s in zip(shape, sub))
        ghosts = n * (grown - math.prod(sub))
        messages = sum(0 if c == 1 else 1 if c == 2 else 2 for c in shape)
        step = ((particles / ranks + ghosts) * t_c + messages * ALPHA
                + 8 * w * ghosts * BETA + 3 * ALPHA * math.log2(ranks))
        if best is None or ghosts < best[0]:
            best = (ghosts, shape, particles * t_c / (ranks * step))
    return best


for dim, particles in [(2, 1e6), (2, 1e7), (3, 1e6), (3, 1e7)]:
    cells = []
    for ranks in (16, 64, 256):
        slabs = efficiency(particles, dim, ranks, True)
        grid = efficiency(particles, dim, ranks, False)
        cells.append(f"{slabs[2]:.2f}" if slabs else "-")
        cells.append(f"{grid[2]:.2f} {'x'.join(map(str, grid[1]))}" if grid else "-")
    print(f"| {dim}D, {particles:.0e} | " + " | ".join(cells) + " |")
