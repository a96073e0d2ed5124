"""A kernel's disk cache follows every kernel source, not only the file the kernel is in.

numba alone stamps a cache with the kernel's own file: a kernel inlining another
file's function would keep running that function's old code after it changed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import shark_sim
from shark_sim import jit

PROBE = '''\
from shark_sim.jit import cached_njit
from shark_sim.model import dynamics as dyn


@cached_njit(nogil=True)
def probe(prm, x_w):
    return dyn.cg_offset(prm, x_w)
'''

RUN = '''\
import numpy as np
from shark_sim import probe_kernel
from shark_sim.model import dynamics as dyn
prm = np.zeros(dyn.N_PARAMS)
prm[dyn.P_M] = 4.0
prm[dyn.P_MW] = 1.0
print(probe_kernel.probe(prm, 0.5), sum(probe_kernel.probe.stats.cache_hits.values()))
'''

CG_OFFSET = 'return float(prm[P_MW] * x_w / prm[P_M])'


def _run(root: Path) -> tuple[float, int]:
    """The probe's x_g (m) for m = 4 kg, m_w = 1 kg, x_w = 0.5 m, and whether it came from the disk cache."""
    env = {key: value for key, value in os.environ.items() if key not in ('NUMBA_CACHE_DIR', 'NUMBA_DISABLE_JIT')}
    env['PYTHONPATH'] = os.pathsep.join([str(root), *sys.path])
    done = subprocess.run([sys.executable, '-c', RUN], env=env, cwd=root, capture_output=True, text=True,
                          timeout=300, check=True)
    value, hits = done.stdout.split()
    return float(value), int(hits)


def test_a_kernel_follows_a_change_to_the_kernel_it_inlines_from_another_file(tmp_path: Path) -> None:
    package = tmp_path / 'shark_sim'
    shutil.copytree(Path(shark_sim.__file__).parent, package, ignore=shutil.ignore_patterns('__pycache__'))
    (package / 'probe_kernel.py').write_text(PROBE, encoding='utf-8')

    assert _run(tmp_path) == (0.125, 0)  # m_w x_w / m, compiled
    assert _run(tmp_path) == (0.125, 1)  # the same sources: loaded from the disk cache
    folders = sorted(path.name for path in (package / '__pycache__').glob('numba-*'))
    assert len(folders) == 1

    dynamics = package / 'model' / 'dynamics.py'
    source = dynamics.read_text(encoding='utf-8')
    assert CG_OFFSET in source
    dynamics.write_text(source.replace(CG_OFFSET, 'return float(2.0 * prm[P_MW] * x_w / prm[P_M])'),
                        encoding='utf-8')
    # probe_kernel.py is unchanged; its kernel must still take the new cg_offset, compiled afresh.
    assert _run(tmp_path) == (0.25, 0)
    assert len(list((package / '__pycache__').glob('numba-*'))) == 2


def test_every_cached_kernel_of_shark_sim_goes_through_cached_njit() -> None:
    # numba's own cache=True anywhere in shark_sim would bring back the stale kernels this module prevents.
    package = Path(shark_sim.__file__).parent
    direct = [path.name for path in package.rglob('*.py')
              if re.search(r"cache=True|'cache': True", path.read_text(encoding='utf-8')) and path.name != 'jit.py']
    assert direct == []
    assert {'dynamics.py', 'batch.py', 'servo.py', 'gait.py'} <= {path.name for path in jit._kernel_sources()}
