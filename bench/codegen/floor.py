#!/usr/bin/env python3
"""floor.py: the hand-counted instruction floor of one controller step
(output + update) on a Cortex-M4 (ARMv7E-M), from the tables of a
generated folder (<prefix>_model.txt; bench/codegen/README.md "The floor").

    python3 floor.py CTRL_DIR/<prefix>_model.txt

Fixed point, per state row with t nonzero terms in g nonzero groups
(A: the block's states, B: y, G: u_app - u):
    3 t            load coefficient, load operand, SMLAL (32 x 32 + 64)
    5 (g - 1)      align a group (64-bit shift by a constant) and add it
    5              the rounding: add the constant, 64-bit shift right
    4              saturate 64 -> state bits (compare high word, select)
    1              store
Per output with t terms in g groups: 3 t + 5 (g - 1) + 5, two saturations
(+-2 full scale and the output clamp, 8) and two stores (u_lin, u).
Float (FPU, single precision), per row: 3 t (VLDR, VLDR, VFMA), add the old
state, clamp at +-1 (4), store: 3 t + 6; per output 3 t + 4 (clamp) + 1
(store) + 4 per input (the non-finite test).
Per step: 10 + 10 nu (entry/exit, u_app - u with its clip and the hold
test, the choice of the y table).
A resonator row of a 16-bit fixed-point controller has two a terms (the
split e = e_hi 2^15 + e_lo), of a 32-bit one a single term.
Prints "floor N".
"""
import sys


def main():
    m = {"rows": [], "outs": []}
    with open(sys.argv[1]) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "row":
                m["rows"].append([float(v) for v in t[1:]])
            elif t[0] == "out":
                m["outs"].append([float(v) for v in t[1:]])
            elif len(t) == 2 and t[0] in ("numeric", "nx", "ny", "nu",
                                          "amax"):
                m[t[0]] = t[1]
    fixed = m["numeric"] == "fixed"
    nx, ny, nu, am = (int(m[k]) for k in ("nx", "ny", "nu", "amax"))
    total = 10 + 10 * nu
    for r in m["rows"]:
        a = r[4:4 + am]
        b = r[4 + am:4 + am + ny]
        g = r[4 + am + ny:4 + am + ny + nu]
        groups = [sum(1 for v in grp if v != 0) for grp in (a, b, g)]
        t = sum(groups)
        if fixed:
            ng = sum(1 for n in groups if n)
            total += 3 * t + 5 * (ng - 1) + 5 + 4 + 1
        else:
            total += 3 * t + 6
    for r in m["outs"]:
        c = r[3:3 + nx]
        d = r[3 + nx:3 + nx + ny]
        groups = [sum(1 for v in grp if v != 0) for grp in (c, d)]
        t = sum(groups)
        if fixed:
            ng = sum(1 for n in groups if n)
            total += 3 * t + 5 * (ng - 1) + 5 + 8 + 2
        else:
            total += 3 * t + 5 + 4 * ny
    print("floor %d" % total)
    return 0


if __name__ == "__main__":
    sys.exit(main())
