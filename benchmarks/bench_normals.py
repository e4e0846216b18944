"""The sensor kernels' standard normal draws: PCG64 stepped in registers against a call per word.

``_normal_kernel.standard_normal_into`` of a locked triad sub-step's 516 draws, called
``--calls`` times in a numba loop, CPU nanoseconds per draw (``time.process_time``), for a
numpy ``PCG64`` Generator through the two paths of the kernel: the state words stepped in
registers (G_PCG64 set, the default) and the bit generator's C ``next_uint64`` called per word
(G_PCG64 zeroed: the path of every other bit generator; same ziggurat code). numpy's own
``Generator.standard_normal(out=)`` of 516 values per call is the third row. The three are
interleaved, ``--runs`` rounds, medians printed with the ratio and the machine's load.

Run: ``PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_normals.py [--calls N] [--runs R]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba
import numpy as np

from gyro_sim_ros.sensor._chain_kernel import bit_generator_pointers
from gyro_sim_ros.sensor._kernel_layout import G_PCG64
from gyro_sim_ros.sensor._normal_kernel import standard_normal_into

DRAWS = 516                  # a locked triad sub-step: 6 thermal + 2 x 3 x 84 pick-off + 6 bias


@numba.njit
def _draw_calls(bitgen, out, calls):
    for _ in range(calls):
        standard_normal_into(bitgen, out)


def _kernel_ns(bitgen, calls: int) -> float:
    out = np.empty(DRAWS)
    start = time.process_time()
    _draw_calls(bitgen, out, calls)
    return (time.process_time() - start) / (calls * DRAWS) * 1e9


def _numpy_ns(rng, calls: int) -> float:
    out = np.empty(DRAWS)
    start = time.process_time()
    for _ in range(calls):
        rng.standard_normal(out=out)
    return (time.process_time() - start) / (calls * DRAWS) * 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=4000, help="calls of 516 draws per timing")
    parser.add_argument("--runs", type=int, default=7, help="interleaved rounds (medians printed)")
    args = parser.parse_args()
    inlined = bit_generator_pointers(np.random.default_rng(1)).astype(np.int64)
    pointer_rng = np.random.default_rng(2)
    pointer = bit_generator_pointers(pointer_rng).astype(np.int64)
    pointer[G_PCG64] = 0                        # the call-per-word path on the same kind of generator
    numpy_rng = np.random.default_rng(3)
    _kernel_ns(inlined, 1), _kernel_ns(pointer, 1)                  # compiled outside the timings
    times = {"registers": [], "pointer": [], "numpy": []}
    load_before = os.getloadavg()
    for _ in range(args.runs):
        times["registers"].append(_kernel_ns(inlined, args.calls))
        times["pointer"].append(_kernel_ns(pointer, args.calls))
        times["numpy"].append(_numpy_ns(numpy_rng, args.calls))
    median = {name: statistics.median(values) for name, values in times.items()}
    print(f"{DRAWS} normals per call x {args.calls} calls, CPU ns per draw, median of {args.runs} interleaved rounds")
    print(f"(load average before {load_before[0]:.2f}, after {os.getloadavg()[0]:.2f})")
    print(f"  PCG64 in registers         {median['registers']:6.2f}")
    print(f"  PCG64 next_uint64 per word {median['pointer']:6.2f}   {median['pointer'] / median['registers']:.2f}x")
    print(f"  numpy standard_normal(out) {median['numpy']:6.2f}   {median['numpy'] / median['registers']:.2f}x")


if __name__ == "__main__":
    main()
