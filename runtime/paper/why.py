#!/usr/bin/env python3
"""why.py: per-tone, per-point amplitudes of a paper experiment, to explain
its fixed-window RMS ratios (issue 7; docs/sim.md "Why the f1-f3 design
did not win on the funnel with the shaker at 90 deg").

    python3 runtime/paper/why.py OUT/e2 [OUT/e3 ...]

For each experiment folder (design/, reduce/, sim/ of one paper.sh run):

1. From sim/log.csv, in the metric's windows (sim/metrics.yaml: before
   [t_on - 2, t_on), after [t_on + 1, t_on + 3)): a least-squares fit of
   a sin + b cos at each excitation tone (sim/manifest.yaml's
   sim.excitation) to every measurement point and the feedback sensor;
   the tone amplitudes before and after, their ratio, and the RMS of what
   the tones do not explain (the rest).  The after window is also fitted
   in its two halves, [1, 2) and [2, 3) s, to show the decay.
2. Frequency domain, the same truth model and controller the sim ran
   (reduce/truth/*.mtx; design/Ac Bc Cc Dc, the double realization of the
   generated code): the sampled plant (ZOH at T) in closed loop, state
   [x; s; u[k-1]] (y = C x + D u[k-1]: sample before write), and the
   steady-state amplitude ratio closed/open loop per tone and point; the
   modal split of each tone at each point (mode i's part Cm_i z_i, open
   and closed loop), which shows which mode carries a tone where.
3. The slowest closed-loop poles (|lambda|, frequency, time constant) and
   how far each has decayed over the window's start (1 s after switch-on).

numpy only.  Prints plain text tables; exit status 1 when a folder lacks a
file it needs.
"""
import math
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


def yaml_num(text, key):
    m = re.search(r'^\s*' + re.escape(key) + r':\s*([-0-9.eE+]+)', text, re.M)
    return float(m.group(1)) if m else None


def expm(A):
    """Scaling and squaring with a Taylor series (small, well-scaled A)."""
    nrm = np.linalg.norm(A, 1)
    s = max(0, int(math.ceil(math.log2(nrm))) + 1) if nrm > 0.5 else 0
    X = A / (2 ** s)
    E = np.eye(A.shape[0])
    term = np.eye(A.shape[0])
    for k in range(1, 30):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def load(folder):
    sim = os.path.join(folder, 'sim')
    met = open(os.path.join(sim, 'metrics.yaml')).read()
    man = open(os.path.join(sim, 'manifest.yaml')).read()
    dman = open(os.path.join(folder, 'design', 'manifest.yaml')).read()
    t_on = yaml_num(met, 'control_on')
    fb = re.search(r'^feedback_sensor:\s*(\S+)', met, re.M).group(1)
    act = re.search(r'^\s*channel:\s*(\S+)', met, re.M).group(1)
    tones = [float(v) for v in re.findall(r'sine:\s*([0-9.eE+-]+)', man)]
    dm = re.search(r'frequencies:\s*\n((?:\s*-\s*[0-9.eE+-]+\n)+)', dman)
    design = [float(v) for v in re.findall(r'-\s*([0-9.eE+-]+)', dm.group(1))]
    T = yaml_num(dman, 'T')
    with open(os.path.join(sim, 'log.csv')) as f:
        head = f.readline().strip().split(',')
    data = np.loadtxt(os.path.join(sim, 'log.csv'), delimiter=',', skiprows=1)
    return dict(t_on=t_on, fb=fb, act=act, tones=tones, design=design, T=T,
                head=head, data=data)


def tone_fit(t, v, tones):
    """Least squares v ~ sum a sin + b cos at the tones (+ offset):
    amplitudes and the RMS of the rest."""
    cols = [np.ones_like(t)]
    for f in tones:
        cols += [np.sin(2 * math.pi * f * t), np.cos(2 * math.pi * f * t)]
    A = np.column_stack(cols)
    c, *_ = np.linalg.lstsq(A, v, rcond=None)
    amp = [math.hypot(c[1 + 2 * i], c[2 + 2 * i]) for i in range(len(tones))]
    rest = v - A @ c
    return amp, math.sqrt(np.mean(rest ** 2))


def rms(v):
    return math.sqrt(np.mean(v ** 2))


def section_log(e):
    t = e['data'][:, 0]
    on = e['t_on']
    names = [h for h in e['head'] if h.startswith('m') or e['fb'] in h]
    win = {'before': (on - 2, on), 'after': (on + 1, on + 3),
           '[1,2)': (on + 1, on + 2), '[2,3)': (on + 2, on + 3)}
    ftxt = ' / '.join('%.3f' % f for f in e['tones'])
    print('  1. from sim/log.csv: tone amplitudes (least squares at %s Hz)'
          % ftxt)
    print('     %-14s %-6s %10s %10s %10s | %10s %10s | %s' %
          ('channel', 'tone', 'before', 'after', 'ratio', '[1,2) s',
           '[2,3) s', 'RMS ratio, rest before/after'))
    for h in names:
        j = e['head'].index(h)
        v = e['data'][:, j]
        res = {}
        for w, (a, b) in win.items():
            sel = (t >= a - 1e-9) & (t < b - 1e-9)
            res[w] = tone_fit(t[sel], v[sel], e['tones']) + (rms(v[sel]),)
        label = h.split(' ')[1] if ' ' in h else h
        for i, f in enumerate(e['tones']):
            b0, a0 = res['before'][0][i], res['after'][0][i]
            extra = ''
            if i == 0:
                extra = '%.1f %%, rest %.3g / %.3g' % (
                    100 * res['after'][2] / res['before'][2],
                    res['before'][1], res['after'][1])
            print('     %-14s f%-5d %10.3g %10.3g %9.1f%% | %10.3g %10.3g | %s'
                  % (label if i == 0 else '', i + 1, b0, a0,
                     100 * a0 / b0 if b0 > 0 else float('nan'),
                     res['[1,2)'][0][i], res['[2,3)'][0][i], extra))


def closed_loop(folder, e):
    R = os.path.join(folder, 'reduce', 'truth')
    D_ = os.path.join(folder, 'design')
    A, B, E, C = (mtx(os.path.join(R, n + '.mtx')) for n in 'ABEC')
    Dm = mtx(os.path.join(R, 'D.mtx')) if os.path.exists(
        os.path.join(R, 'D.mtx')) else np.zeros((C.shape[0], B.shape[1]))
    Cm = mtx(os.path.join(R, 'Cm.mtx'))
    fr = mtx(os.path.join(R, 'freq_hz.mtx')).ravel()
    Ac, Bc, Cc, Dc = (mtx(os.path.join(D_, n + '.mtx'))
                      for n in ('Ac', 'Bc', 'Cc', 'Dc'))
    rman = open(os.path.join(folder, 'reduce', 'manifest.yaml')).read()
    outs = re.findall(r'y\d+:\s*"(\S+) \[', rman)
    ins = re.findall(r'u\d+:\s*"(\S+) \[', rman)
    meas = re.findall(r'm\d+:\s*"(\S+) \[', rman)
    si, ai = outs.index(e['fb']), ins.index(e['act'])
    T = e['T']
    nx, nu, nw = A.shape[0], B.shape[1], E.shape[1]
    M = np.zeros((nx + nu + nw, nx + nu + nw))
    M[:nx, :nx] = A * T
    M[:nx, nx:nx + nu] = B * T
    M[:nx, nx + nu:] = E * T
    X = expm(M)
    Phi, Gam, Eps = X[:nx, :nx], X[:nx, nx:nx + nu], X[:nx, nx + nu:]
    ga, c, d = Gam[:, ai], C[si], Dm[si, ai]
    nc = Ac.shape[0]
    n = nx + nc + 1
    # z = [x; s; up]; y = c x + d up; u = Cc s + Dc y
    Ku = np.zeros(n)
    Ku[:nx] = Dc[0, 0] * c
    Ku[nx:nx + nc] = Cc[0]
    Ku[-1] = Dc[0, 0] * d
    Cy = np.zeros(n)
    Cy[:nx] = c
    Cy[-1] = d
    Acl = np.zeros((n, n))
    Acl[:nx, :nx] = Phi
    Acl[:nx] += np.outer(ga, Ku)
    Acl[nx:nx + nc, nx:nx + nc] = Ac
    Acl[nx:nx + nc] += np.outer(Bc[:, 0], Cy)
    Acl[-1] = Ku
    Ecl = np.zeros(n)
    Ecl[:nx] = Eps[:, 0]
    return dict(Phi=Phi, Eps=Eps[:, 0], Acl=Acl, Ecl=Ecl, Cm=Cm, c=c, nx=nx,
                fr=fr, meas=meas, r=nx // 2, ba=B[nx // 2:, ai],
                bw=E[nx // 2:, 0])


def section_freq(folder, e, cl):
    T, nx, r = e['T'], cl['nx'], cl['r']
    print('  2. steady state, truth model + controller (ZOH at T = %g s):'
          % T)
    print('     modal drive (B, E rows of dz/dt) and sense (C) of the four '
          'lowest truth modes: %s %s, shaker %s, %s %s' % (
              e['act'], ' '.join('%.2e' % v for v in cl['ba'][:4]),
              ' '.join('%.2e' % v for v in cl['bw'][:4]), e['fb'],
              ' '.join('%.2e' % v for v in cl['c'][:4])))
    print('     closed/open amplitude per tone; modal parts |Cm_i z_i| of '
          'the four lowest truth modes (%s Hz), open -> closed' %
          ', '.join('%.3f' % f for f in cl['fr'][:4]))
    for i, f in enumerate(e['tones']):
        zq = np.exp(1j * 2 * math.pi * f * T)
        xo = np.linalg.solve(zq * np.eye(nx) - cl['Phi'], cl['Eps'])
        zc = np.linalg.solve(zq * np.eye(cl['Acl'].shape[0]) - cl['Acl'],
                             cl['Ecl'])
        xc = zc[:nx]
        yo, yc = abs(cl['c'] @ xo), abs(cl['c'] @ xc)
        parts = []
        for q in range(min(4, r)):
            po = abs(cl['c'][q] * xo[q] + cl['c'][r + q] * xo[r + q])
            pc = abs(cl['c'][q] * xc[q] + cl['c'][r + q] * xc[r + q])
            parts.append('m%d %.2e->%.2e' % (q + 1, po, pc))
        print('     f%d = %.3f Hz: feedback %s closed/open %.2e   %s' %
              (i + 1, f, e['fb'], yc / yo if yo > 0 else float('nan'),
               '  '.join(parts)))
        for j, p in enumerate(cl['meas']):
            mo, mc = cl['Cm'][j] @ xo, cl['Cm'][j] @ xc
            parts = []
            for q in range(min(4, r)):
                po = abs(cl['Cm'][j, q] * xo[q] + cl['Cm'][j, r + q] * xo[r + q])
                pc = abs(cl['Cm'][j, q] * xc[q] + cl['Cm'][j, r + q] * xc[r + q])
                parts.append('m%d %.2e->%.2e' % (q + 1, po, pc))
            print('       %-4s |m| %.3e -> %.3e (%6.1f %%)   %s' %
                  (p, abs(mo), abs(mc), 100 * abs(mc) / abs(mo),
                   '  '.join(parts)))


def section_poles(e, cl):
    lam = np.linalg.eigvals(cl['Acl'])
    order = np.argsort(-abs(lam))
    T = e['T']
    print('  3. slowest closed-loop poles (radius %.6f):' % abs(lam).max())
    shown = 0
    for k in order:
        l = lam[k]
        if l.imag < 0:
            continue
        f = abs(np.angle(l)) / (2 * math.pi * T)
        tau = -T / math.log(abs(l)) if abs(l) < 1 else float('inf')
        print('     |lambda| %.6f  %7.3f Hz  tau %6.2f s  left after 1 s '
              '%5.1f %%' % (abs(l), f, tau, 100 * abs(l) ** (1.0 / T)))
        shown += 1
        if shown == 6:
            break


def main(argv):
    if len(argv) < 2:
        print(__doc__.split('\n\n')[1])
        return 1
    for folder in argv[1:]:
        try:
            e = load(folder)
        except (OSError, AttributeError, ValueError) as err:
            print('why.py: %s: %s' % (folder, err), file=sys.stderr)
            return 1
        print('%s: design tones %s Hz, pair %s-%s, switch-on %g s' %
              (os.path.basename(os.path.normpath(folder)),
               ', '.join('%.3f' % f for f in e['design']), e['act'], e['fb'],
               e['t_on']))
        section_log(e)
        try:
            cl = closed_loop(folder, e)
        except (OSError, ValueError) as err:
            print('  (no frequency-domain part: %s)' % err)
            continue
        section_freq(folder, e, cl)
        section_poles(e, cl)
        print()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
