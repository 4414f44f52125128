#!/usr/bin/env python3
"""Checks the equations of the Gen3 lite analytic IK (cellmate/ik/gen3_lite_ik.cpp, seed 003 §4) with sympy.

1. From the DH model (seed 003 Table 1, eqs. (1a)/(1b)) it derives Q1^T (r - a1) (eqs. (4)-(6)), the last column
   and last row of Q3^T Q2^T Q1^T Q (eqs. (10), (11c)-(11e)), and prints them.
2. With the A_i, B_i of eqs. (8) and (12) as the C++ builds them, it expands (13c), reduces s4^2 = 1 - c4^2 and
   s1^2 = 1 - c1^2 with c4 from (7), for random rational DH lengths and pose entries (exact arithmetic), and prints
   the monomials of V and W: they are those of seed eqs. (15b)/(15c) (V: degree 3, W: degree 4), which is why the
   C++ may drop the higher coefficients that its floating-point arithmetic leaves as rounding noise.
Run: python3 scripts/derive_gen3_lite_ik.py   (about a second)
"""
import random

import sympy as sp

t = sp.symbols("t1:7")
b = sp.symbols("b1:7")
a2 = sp.Symbol("a2")
alpha = [sp.pi / 2, sp.pi, sp.pi / 2, sp.pi / 2, sp.pi / 2, 0]
A = [0, a2, 0, 0, 0, 0]


def Q(i):  # (1a)
    th, al = t[i], alpha[i]
    return sp.Matrix([[sp.cos(th), -sp.cos(al) * sp.sin(th), sp.sin(al) * sp.sin(th)],
                      [sp.sin(th), sp.cos(al) * sp.cos(th), -sp.sin(al) * sp.cos(th)],
                      [0, sp.sin(al), sp.cos(al)]])


def av(i):  # (1b)
    return sp.Matrix([A[i] * sp.cos(t[i]), A[i] * sp.sin(t[i]), b[i]])


Qs = [Q(i) for i in range(6)]
r = sp.zeros(3, 1)
P = sp.eye(3)
for i in range(5):  # (3)
    r += P * av(i)
    P = P * Qs[i]
lhs = Qs[0].T * (r - av(0))
print("Q1^T (r - a1)  [(4): = r1 c1 + r2 s1, (5): = r3 - b1, (6): = r1 s1 - r2 c1]:")
for k in range(3):
    print("  ", sp.simplify(sp.trigsimp(lhs[k])))

d = sp.Symbol("d")  # theta3 - theta2
q = sp.Matrix(3, 3, lambda i, j: sp.Symbol("q%d%d" % (i + 1, j + 1)))
N = (Qs[0] * Qs[1] * Qs[2]).T * q


def sub32(e):
    e = sp.expand(sp.expand_trig(sp.trigsimp(e))).subs(t[2], t[1] + d)
    return sp.simplify(sp.expand_trig(sp.expand(e)))


print("Q4 Q5 Q6 =", sp.simplify(Qs[3] * Qs[4] * Qs[5]))
for name, (i, j) in (("m13", (0, 2)), ("m23", (1, 2)), ("m33", (2, 2)), ("n31", (2, 0)), ("n32", (2, 1))):
    print("  %s = %s" % (name, sub32(N[i, j])))

# 2. Degrees of V and W, exactly, for random rational numbers.
c, s, s4 = sp.symbols("c s s4")
random.seed(3)
R = lambda: sp.Rational(random.randint(-1000, 1000), 1000)
b1, b2, b3, b4, b5, a2v = [R() for _ in range(6)]
r1, r2, r3 = R(), R(), R()
q13, q23, q33 = R(), R(), R()
X = r1 * c + r2 * s
Y = r3 - b1
c4 = (r1 * s - r2 * c + b3 - b2) / b5  # (7)
u = q13 * c + q23 * s
w = -q13 * s + q23 * c
A1, A2, A3 = -q33 * s4, u * s4, -c4 * w  # (12)
B1 = -2 * b4 * X + 2 * b5 * Y * s4  # (8)
B2 = -2 * b5 * X * s4 - 2 * b4 * Y
B3 = X**2 + Y**2 + b4**2 + b5**2 * s4**2 - a2v**2
E = sp.expand((A2 * B3 - A3 * B2)**2 + (A3 * B1 - A1 * B3)**2 - (A1 * B2 - A2 * B1)**2)  # (13c)


def reduce(e, var, sq):
    out = 0
    for (k,), coef in sp.Poly(sp.expand(e), var).terms():
        out += coef * sq**(k // 2) * var**(k % 2)
    return sp.expand(out)


E = reduce(reduce(E, s4, 1 - c4**2), s, 1 - c**2)
V, W = E.coeff(s4, 1), E.coeff(s4, 0)  # (15a): V s4 + W = 0
print("V monomials (c1^i s1^j):", sorted(sp.Poly(V, c, s).monoms(), reverse=True))
print("W monomials (c1^i s1^j):", sorted(sp.Poly(W, c, s).monoms(), reverse=True))
F = reduce(W**2 + (c4**2 - 1) * V**2, s, 1 - c**2)  # (16) / b5^2
print("(16) leading monomials:", sorted(sp.Poly(F, c, s).monoms(), reverse=True)[:3], "-> degree 16 in T1")
