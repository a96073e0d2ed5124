"""Two checkouts' setpoint -> receipt latency side by side, each beside the raw ping-pong of its own run.

    git worktree add /tmp/before <rev>
    CYCLONEDDS_URI=file://$PWD/src/shark_sim/config/cyclonedds_loopback.xml ROS_DOMAIN_ID=191 \\
        .venv/bin/python benchmarks/bench_latency_ab.py /tmp/before . --runs 3

Each run is a fresh process with the checkout's packages (``src/<pkg>``) on its path
that runs this checkout's ``bench_graph.setpoint_latency`` (a paced sim_node of that
checkout, the setpoints published through that checkout's backend) and then
``bench_graph.raw_ping_pong``, the floor, in the same process: on a shared machine
the ratio to the raw figure of the same run moves less than either figure does.
The two checkouts alternate, so both see the same neighbours' load.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
from pathlib import Path

from ab import checkouts_parser, pythonpath

CHILD = '''
import sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import bench_graph
from shark_backend import Node, ros
ros.init(args=['bench'], domain_id=bench_graph.DOMAIN)
node = Node('bench_latency')
try:
    ages = bench_graph.setpoint_latency(node, int(sys.argv[2]))
finally:
    node.destroy_node()
    ros.try_shutdown()
raw = bench_graph.raw_ping_pong(int(sys.argv[2]))
print(np.median(ages), np.percentile(ages, 99), np.median(raw), np.percentile(raw, 99))
'''


def latencies(checkout: Path, count: int) -> tuple[float, float, float, float]:
    """p50 and p99 of setpoint -> receipt, then of the raw ping-pong, s, of one run of ``checkout``."""
    benchmarks = Path(__file__).resolve().parent
    path = pythonpath(checkout)
    done = subprocess.run([sys.executable, '-c', CHILD, str(benchmarks), str(count)],
                          env={**os.environ, 'PYTHONPATH': path}, cwd=checkout, capture_output=True, text=True,
                          timeout=600, check=True)
    p50, p99, raw50, raw99 = (float(word) for word in done.stdout.split()[-4:])
    return p50, p99, raw50, raw99


def main() -> int:
    parser = checkouts_parser(__doc__, 3)
    parser.add_argument('--count', type=int, default=2000, help='setpoints (and ping-pongs) in each run')
    args = parser.parse_args()
    results: dict[str, list[tuple[float, float, float, float]]] = {'before': [], 'after': []}
    for run in range(args.runs):
        for name, values in results.items():
            values.append(latencies(getattr(args, name).resolve(), args.count))
            p50, p99, raw50, raw99 = values[-1]
            print(f'run {run + 1}/{args.runs} {name}: p50 {p50 * 1e3:.3f} ms ({p50 / raw50:.2f} x raw '
                  f'{raw50 * 1e3:.3f}), p99 {p99 * 1e3:.3f} ms ({p99 / raw99:.2f} x raw {raw99 * 1e3:.3f})',
                  flush=True)
    for name, values in results.items():
        p50 = statistics.median(v[0] / v[2] for v in values)
        p99 = statistics.median(v[1] / v[3] for v in values)
        print(f'{name:6s} median of the runs: p50 {p50:.2f} x raw, p99 {p99:.2f} x raw; p50 '
              f'{statistics.median(v[0] for v in values) * 1e3:.3f} ms, p99 '
              f'{statistics.median(v[1] for v in values) * 1e3:.3f} ms')
    return 0


if __name__ == '__main__':
    sys.exit(main())
