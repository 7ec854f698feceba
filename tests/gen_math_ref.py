"""Prints the reference table of tests/test_math.c (mpmath at 40 digits)."""
import mpmath as mp

mp.mp.dps = 40
XS = [1e-8, 1e-3, 0.01, 0.1, 0.25, 0.5, 0.75, 1.25, 1.75, 2.5, 3.0, 4.5, 7.25, 9.99,
      10.0, 12.5, 33.3, 100.0, 1234.5, 1e5, 1e8]
for x in XS:
    d = mp.nstr(mp.digamma(x), 20, min_fixed=-1, max_fixed=-1)
    g = mp.nstr(mp.loggamma(x), 20, min_fixed=-1, max_fixed=-1)
    print("    {%.17g, %s, %s}," % (x, d, g))
