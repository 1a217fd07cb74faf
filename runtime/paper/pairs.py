#!/usr/bin/env python3
"""pairs.py: the modal drive and observation numbers behind the paper's
pair comparison (issue 7: "the pair comparison ... is reported with the
participation table that explains it"), read from one reduce/ folder.

    python3 runtime/paper/pairs.py REDUCE ACTUATOR SENSOR_A SENSOR_B [FMAX]

For every mode of the truth model (REDUCE/truth/: all modes to truth_fmax,
mass-normalized, x = [z; dz/dt] as in (1.5)) below FMAX (default 1.1 x the
highest design-model frequency, REDUCE/freq_hz.mtx), and for which of them
the design model holds:

  shaker  |phi_i' f|     the modal force of the disturbance (E, lower half)
  ACT     |phi_i' b|     the actuator channel's modal drive (B column)
  SEN     |c phi_i|      each sensor channel's modal observation (C row,
                         V per unit modal displacement)
  ACT-SEN |phi_i' b| |c phi_i|   the pair's modal loop gain (the residue
                         of mode i in the actuator-to-sensor response, up
                         to 1 / (omega_i^2 - omega^2))

These are the unnormalized drive_abs / sense_abs numbers of
participation.yaml (docs/reduce.md), taken from the state-space matrices
the design and sim stages use.  numpy only; plain text.
"""
import os
import re
import sys

import numpy as np


def mtx(path):
    """Dense Matrix Market 'array real general' (column-major)."""
    with open(path) as f:
        lines = [l for l in f if not l.startswith('%')]
    m, n = (int(v) for v in lines[0].split()[:2])
    vals = np.array([float(v) for l in lines[1:] for v in l.split()])
    return vals.reshape((n, m)).T


def channels(manifest, section):
    """{name: 0-based index} of a data.<section> mapping ("u2: A2R [V]"),
    block style (one entry a line) or flow style ({u1: "A1L [V]", ...})."""
    m = re.search(r'^  ' + section + r':\s*\n((?:    \w+: .*\n)+)', manifest,
                  re.M)
    if m is not None:
        items = m.group(1).splitlines()
    else:
        m = re.search(r'^  ' + section + r':\s*\{(.*)\}\s*$', manifest, re.M)
        if m is None:
            raise SystemExit('pairs.py: no data.%s in the reduce manifest'
                             % section)
        items = m.group(1).split(',')
    out = {}
    for k, item in enumerate(items):
        name = item.split(':', 1)[1].strip().strip('"').split(' ')[0]
        out[name] = k
    return out


def main(argv):
    if len(argv) < 5:
        print(__doc__)
        return 2
    red, act, sa, sb = argv[1:5]
    man = open(os.path.join(red, 'manifest.yaml')).read()
    ins = channels(man, 'inputs')
    outs = channels(man, 'outputs')
    for n, d in ((act, ins), (sa, outs), (sb, outs)):
        if n not in d:
            raise SystemExit('pairs.py: no channel %s in %s' % (n, red))
    fd = mtx(os.path.join(red, 'freq_hz.mtx'))[:, 0]
    tr = os.path.join(red, 'truth')
    ft = mtx(os.path.join(tr, 'freq_hz.mtx'))[:, 0]
    fmax = float(argv[5]) if len(argv) > 5 else 1.1 * max(fd)
    r = len(ft)
    B = mtx(os.path.join(tr, 'B.mtx'))
    C = mtx(os.path.join(tr, 'C.mtx'))
    E = mtx(os.path.join(tr, 'E.mtx'))
    b = np.abs(B[r:, ins[act]])
    f = np.abs(E[r:, 0])
    ca = np.abs(C[outs[sa], :r])
    cb = np.abs(C[outs[sb], :r])
    print('truth modes below %.1f Hz (design model: %s Hz)'
          % (fmax, ', '.join('%.3f' % v for v in fd)))
    print('%-4s %9s %-6s %10s %10s %10s %10s %10s %10s %8s' %
          ('mode', 'f [Hz]', 'design', 'shaker', act, sa, sb,
           act + '-' + sa, act + '-' + sb, sb + '/' + sa))
    less, more = [], []
    for i in range(r):
        if ft[i] >= fmax:
            break
        ind = 'yes' if np.min(np.abs(fd - ft[i])) < 1e-6 * ft[i] else 'no'
        if ind == 'yes' and ca[i] > 0:
            q = cb[i] / ca[i]
            (less if q < 1 else more).append('%d (x%.2f)' % (i + 1, q))
        print('%-4d %9.4f %-6s %10.3g %10.3g %10.4g %10.4g %10.3g %10.3g %8.2f'
              % (i + 1, ft[i], ind, f[i], b[i], ca[i], cb[i], b[i] * ca[i],
                 b[i] * cb[i], cb[i] / ca[i] if ca[i] > 0 else float('inf')))
    print('design modes %s sees less than %s: %s; more: %s'
          % (sb, sa, ', '.join(less) or 'none', ', '.join(more) or 'none'))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
