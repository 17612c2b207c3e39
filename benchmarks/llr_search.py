"""The LLR's two searches side by side, and the rows the index looks at: the measurement
behind ``search = "auto"``'s judgement (``mlac.approximators.llr._index.SCAN_COST``).

    python benchmarks/llr_search.py [--dims 2 4 6 8] [--rows 4000 16000 64000]

For every memory shape (rows spread uniformly over [-1, 1]^d, or along a slow random walk
as an agent's samples lie), dimension and size, it fills a brute-force and an index LLR
(k = 20, full memory) with the same rows, then times a query (value and Jacobian, no
neighbour cache) near 300 of the rows by each, and counts the rows the index's searches
scanned.  ``fill / scanned`` is what the judgement compares with ``SCAN_COST``: the index
should win where it is the larger, and lose where it is the smaller.  Times are the best of
three passes, in microseconds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mlac.approximators import LLR
from mlac.approximators.llr import _index
from mlac.approximators.llr import _kernels as _k


def memory(shape: str, d: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """n rows of d inputs: uniform in [-1, 1]^d, or along a random walk squashed by tanh."""
    if shape == "uniform":
        return rng.uniform(-1.0, 1.0, (n, d))
    return np.tanh(np.cumsum(rng.normal(0.0, 0.02, (n, d)), axis=0))


def filled(search: str, rows: np.ndarray, k: int) -> LLR:
    n, d = rows.shape
    llr = LLR(d, 1, memory_size=n, neighbours=k, learning_rate=0.0, search=search, cache_size=0)
    for x in rows:
        llr.update(x, 0.0, 0.0)
    return llr


def query_us(llr: LLR, queries: np.ndarray, passes: int = 3) -> float:
    best = np.inf
    for _ in range(passes):
        start = time.perf_counter()
        for x in queries:
            llr.value_and_jacobian(x)
        best = min(best, time.perf_counter() - start)
    return best / len(queries) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dims", type=int, nargs="+", default=[2, 4, 6, 8])
    parser.add_argument("--rows", type=int, nargs="+", default=[4000, 16000, 64000])
    parser.add_argument("--neighbours", type=int, default=20)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print("| memory | d | rows | brute µs | index µs | rows scanned | fill / scanned | faster |")
    print("|---|---|---|---|---|---|---|---|")
    for shape in ("uniform", "walk"):
        for d in args.dims:
            for n in args.rows:
                rows = memory(shape, d, n, rng)
                queries = rows[rng.integers(0, n, 300)] + rng.normal(0.0, 0.01, (300, d))
                brute = query_us(filled("brute", rows, args.neighbours), queries)
                index = filled("index", rows, args.neighbours)
                index.value(queries[0])  # built
                header = index._meta[index._meta[_k.META_IX_AT] :]
                header[_index.IX_SCANNED] = header[_index.IX_SEARCHES] = 0
                indexed = query_us(index, queries)
                scanned = header[_index.IX_SCANNED] / header[_index.IX_SEARCHES]
                faster = "index" if indexed < brute else "brute"
                print(
                    f"| {shape} | {d} | {n} | {brute:.1f} | {indexed:.1f} | {scanned:.0f} "
                    f"| {n / scanned:.1f} | {faster} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
