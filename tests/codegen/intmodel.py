#!/usr/bin/env python3
"""intmodel.py: an independent integer model of the generated fixed-point
controller, written from the arithmetic documented in docs/codegen.md and
the generated <prefix>_internal.h (it shares no code with the emitter).

    python3 intmodel.py ctrl_model.txt [--stress N]

Reads the tables and test vectors of <prefix>_model.txt (row lines:
F, the shifts F - f of the groups a, b, g, the integers of a, b, g, then
the shift and integers of bs, used instead of b while |du| > FS/256),
runs the vectors
with Python integers (which cannot overflow), asserts that every partial
sum of the C evaluation order fits in int64, and that every output equals
the vector's u bit for bit.  --stress N then runs N steps of extreme
inputs (y and u_app at +-full scale, random signs) and checks the int64
bound again.  Exit 0 on success, 1 on a mismatch or overflow.
"""
import random
import sys

I64 = (1 << 63) - 1
worst = [0]


def chk(v):
    if not (-I64 - 1 <= v <= I64):
        raise OverflowError("partial sum %d leaves int64" % v)
    if abs(v) > worst[0]:
        worst[0] = abs(v)
    return v


def sat(v, lim):
    return lim if v > lim else -lim if v < -lim else v


def rnd(tot, F):
    return chk(tot + (1 << (F - 1))) >> F    # Python >> is floor: arithmetic


def load(path):
    m = {"blocks": [], "rows": [], "outs": [], "vecs": []}
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "block":
                m["blocks"].append((int(t[1]), int(t[2])))
            elif t[0] == "row":
                m["rows"].append([int(float(v)) for v in t[1:]])
            elif t[0] == "out":
                m["outs"].append([int(float(v)) for v in t[1:]])
            elif t[0] == "vec":
                m["vecs"].append([int(float(v)) for v in t[1:]])
            elif t[0] == "numeric":
                m["numeric"] = t[1]
            elif len(t) == 2:
                try:
                    m[t[0]] = int(t[1])
                except ValueError:
                    m[t[0]] = t[1]
    return m


class Ctrl:
    def __init__(self, m):
        self.m = m
        self.nx, self.ny, self.nu = m["nx"], m["ny"], m["nu"]
        self.x = [0] * self.nx
        self.ulin = [0] * self.nu
        self.wide = m["wide"]
        self.xmax = m["xmax"]
        self.ulim = m["ulim"]
        self.esc = 1 << m["esplit"]
        self.amax = m.get("amax", 2)
        starts = [b[1] for b in m["blocks"]] + [self.nx]
        self.size = {starts[k]: starts[k + 1] - starts[k] for k in range(len(m["blocks"]))}

    def row(self, i, xs, y, du, hold):
        """xs: the operands of the a coefficients, in order."""
        r = self.m["rows"][i]
        F, sa, sb, sg = r[0:4]
        am = self.amax
        a = r[4:4 + am]
        b = r[4 + am:4 + am + self.ny]
        g = r[4 + am + self.ny:4 + am + self.ny + self.nu]
        o = 4 + am + self.ny + self.nu
        if hold:              # internal model held: bs and its shift
            sb = r[o]
            b = r[o + 1:o + 1 + self.ny]
        aa = 0
        for j, xv in enumerate(xs):
            aa = chk(aa + chk(a[j] * xv))
        ab = 0
        for j in range(self.ny):
            ab = chk(ab + chk(b[j] * y[j]))
        ag = 0
        for j in range(self.nu):
            ag = chk(ag + chk(g[j] * du[j]))
        tot = chk(chk(aa * (1 << sa)) + chk(ab * (1 << sb)))
        tot = chk(tot + chk(ag * (1 << sg)))
        return rnd(tot, F)

    def output(self, y):
        u = []
        for mm in range(self.nu):
            r = self.m["outs"][mm]
            Fu, sc, sd = r[0:3]
            c = r[3:3 + self.nx]
            d = r[3 + self.nx:3 + self.nx + self.ny]
            ac = 0
            for j in range(self.nx):
                ac = chk(ac + chk(c[j] * self.x[j]))
            ad = 0
            for j in range(self.ny):
                ad = chk(ad + chk(d[j] * y[j]))
            v = sat(rnd(chk(chk(ac * (1 << sc)) + chk(ad * (1 << sd))), Fu), self.wide)
            self.ulin[mm] = v
            u.append(sat(v, self.ulim))
        return u

    def update(self, y, ua):
        du = [sat(chk(ua[j] - self.ulin[j]), self.wide) for j in range(self.nu)]
        thr = self.wide >> 9          # 1/256 of full scale
        hold = any(abs(d) > thr for d in du)
        x = self.x
        for kind, i in self.m["blocks"]:
            n = self.size[i]
            if kind == 2:     # magic circle, e split as e_hi esc + e_lo
                d0 = self.row(i, [chk(x[i + 1] * self.esc), x[i + 1]], y, du, hold)
                x[i] = sat(chk(x[i] + d0), self.xmax)
                d1 = self.row(i + 1, [chk(x[i] * self.esc), x[i]], y, du, hold)
                x[i + 1] = sat(chk(x[i + 1] + d1), self.xmax)
            else:             # real pole, pair, cluster: from the old states
                xs = x[i:i + n]
                d = [self.row(i + r, xs, y, du, hold) for r in range(n)]
                for r in range(n):
                    x[i + r] = sat(chk(x[i + r] + d[r]), self.xmax)


def main():
    m = load(sys.argv[1])
    if m.get("numeric") != "fixed":
        print("intmodel: not a fixed-point model")
        return 1
    ny, nu = m["ny"], m["nu"]
    c = Ctrl(m)
    bad = 0
    for k, v in enumerate(m["vecs"]):
        y, ua, uref = v[:ny], v[ny:ny + nu], v[ny + nu:ny + 2 * nu]
        u = c.output(y)
        if u != uref:
            if bad < 5:
                print("step %d: model %s, vectors %s" % (k, u, uref))
            bad += 1
        c.update(y, ua)
    print("intmodel: %d steps, %d mismatches, largest partial sum 2^%.2f"
          % (len(m["vecs"]), bad, worst[0].bit_length() if worst[0] else 0))
    if "--stress" in sys.argv:
        n = int(sys.argv[sys.argv.index("--stress") + 1])
        rng = random.Random(1)
        full = m["xmax"]
        c = Ctrl(m)
        worst[0] = 0
        for k in range(n):
            y = [rng.choice((-full - 1, full)) for _ in range(ny)]
            c.output(y)
            ua = [rng.choice((-full - 1, full)) for _ in range(nu)]
            c.update(y, ua)
        print("intmodel: stress %d steps at full scale: largest partial sum "
              "2^%d, states %s" % (n, worst[0].bit_length(),
                                   "saturated" if max(map(abs, c.x)) == full else "inside"))
    return 1 if bad else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except OverflowError as e:
        print("intmodel: OVERFLOW:", e)
        sys.exit(1)
