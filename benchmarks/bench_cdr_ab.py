"""Two checkouts' DDS-backend CDR side by side: a tail setpoint (JointState) encoded and decoded, in us.

    git worktree add /tmp/before <rev>
    .venv/bin/python benchmarks/bench_cdr_ab.py /tmp/before . --runs 3

Each run is a fresh process with the checkout's packages (``src/<pkg>``) on its path that
times ``shark_backend.dds.messages.serialize`` on fresh setpoints built from lists (as a
controller builds them, so any normalization counts) and the type's ``deserializer`` on
their bytes: the best of five repeats of 5000 calls each. The checkouts alternate.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys

from ab import checkouts_parser, pythonpath

CHILD = '''
import timeit
from shark_backend.dds import messages
typename = 'sensor_msgs/msg/JointState'
JointState = messages.message_class(typename)
def setpoint():
    return JointState(name=['tail_joint_1', 'tail_joint_2', 'tail_joint_3'], position=[0.1, 0.2, 0.3],
                      velocity=[0.0] * 3)
fresh = iter([setpoint() for _ in range(30000)])
data = messages.serialize(setpoint(), typename)
decode = messages.deserializer(typename)
def best(call):
    return min(timeit.repeat(call, number=5000, repeat=5)) / 5000 * 1e6
print(best(lambda: messages.serialize(next(fresh), typename)), best(lambda: decode(data)))
'''


def main() -> int:
    args = checkouts_parser(__doc__ or '', 3).parse_args()
    figures: dict[str, list[tuple[float, float]]] = {'before': [], 'after': []}
    for run in range(args.runs):
        for label, checkout in (('before', args.before), ('after', args.after)):
            env = {**os.environ, 'PYTHONPATH': pythonpath(checkout.resolve())}
            done = subprocess.run([sys.executable, '-c', CHILD], env=env, capture_output=True, text=True,
                                  timeout=300, check=True)
            encode, decode = (float(word) for word in done.stdout.split())
            figures[label].append((encode, decode))
            print(f'run {run + 1}/{args.runs} {label}: encode {encode:.2f} us, decode {decode:.2f} us', flush=True)
    medians = {label: (statistics.median(e for e, _ in rows), statistics.median(d for _, d in rows))
               for label, rows in figures.items()}
    for label, (encode, decode) in medians.items():
        print(f'{label:6s} median: encode {encode:.2f} us, decode {decode:.2f} us')
    print(f'after / before: encode {medians["after"][0] / medians["before"][0]:.2f}, '
          f'decode {medians["after"][1] / medians["before"][1]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
