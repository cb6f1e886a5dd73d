"""An exhaustive search of Dubins words, independent of guidance.kinematics.min_time's closed forms.

Every word is a one-parameter family: after the first arc ``t`` the rest is fixed by tangency
(``CSC``: the straight line from the end of the first arc is tangent to the goal's circle with the
right sense; ``CCC``: the middle circle touches the goal's circle, centres ``2R`` apart). So each word's
paths are the roots of one scalar function of ``t`` on ``[0, 2 pi]``: bracketed between its
extrema (found on a grid, polished by golden section), polished by bisection, and every candidate is then flown by composing its segments (:func:`compose`) and kept
only if it ends on the goal pose. Math frame: x east, y north, heading counter-clockwise from east.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2 * np.pi
SIGN = {"L": 1.0, "R": -1.0}


def compose(x, y, th, word, lengths, r):
    """End pose after flying ``word`` with segment ``lengths`` (m), arrays, by circle geometry."""
    for kind, ln in zip(word, lengths):
        if kind == "S":
            x, y = x + ln * np.cos(th), y + ln * np.sin(th)
        else:
            sg = SIGN[kind]
            cx, cy = x - sg * r * np.sin(th), y + sg * r * np.cos(th)
            th = th + sg * ln / r
            x, y = cx + sg * r * np.sin(th), cy - sg * r * np.cos(th)
    return x, y, th


def _centres(x0, y0, th0, x1, y1, th1, r, word):
    s1, s3 = SIGN[word[0]], SIGN[word[2]]
    return (x0 - s1 * r * np.sin(th0), y0 + s1 * r * np.cos(th0),
            x1 - s3 * r * np.sin(th1), y1 + s3 * r * np.cos(th1))


def _word_g(t, th0, c1x, c1y, c3x, c3y, r, word):
    """Tangency function of the first arc t, and the geometry at t."""
    s1, s3 = SIGN[word[0]], SIGN[word[2]]
    h = th0 + s1 * t
    sh, ch = np.sin(h), np.cos(h)
    px, py = c1x + s1 * r * sh, c1y - s1 * r * ch
    if word[1] == "S":
        # signed distance of C3 from the line through P along h, less the side it must be on
        return ch * (c3y - py) - sh * (c3x - px) - s3 * r, (h, px, py, c3x, c3y)
    c2x, c2y = px + s1 * r * sh, py - s1 * r * ch  # centre of the middle circle (sense -s1)
    return np.hypot(c2x - c3x, c2y - c3y) - 2 * r, (h, px, py, c2x, c2y, c3x, c3y)


def _golden(f, lo, hi, iterations=25):
    """Maximiser of f on [lo, hi] per element (f unimodal there), golden section (one f per step)."""
    gr = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo.copy(), hi.copy()
    c, d = b - gr * (b - a), a + gr * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        left = fc > fd  # the maximum is in [a, d]
        a, b = np.where(left, a, c), np.where(left, d, b)
        new = np.where(left, b - gr * (b - a), a + gr * (b - a))
        fn = f(new)
        c, d = np.where(left, new, d), np.where(left, c, new)
        fc, fd = np.where(left, fn, fd), np.where(left, fc, fn)
    return 0.5 * (a + b)


def word_candidates(x0, y0, th0, x1, y1, th1, r, word, grid=32):
    """All paths of one word: lengths (N, 2) with NaN for absent roots.

    The tangency function g(t) has one maximum and one minimum per turn of t (the first arc moves
    the line, or the middle circle, once round); both are located on a grid and polished by golden
    section, and each of the two monotone stretches between them is searched for a root by bisection.
    """
    n = x0.shape[0]
    a = [v for v in (x0, y0, th0, x1, y1, th1)]
    geo = (th0,) + _centres(*a, r, word)
    t = np.linspace(0.0, TWO_PI, grid, endpoint=False)
    gg, _ = _word_g(t[None, :], *(v[:, None] for v in geo), r, word)
    step = TWO_PI / grid

    def g(tt):
        return _word_g(tt, *geo, r, word)[0]
    kmax, kmin = np.argmax(gg, axis=1), np.argmin(gg, axis=1)
    tmax = _golden(g, t[kmax] - step, t[kmax] + step)
    tmin = _golden(lambda tt: -g(tt), t[kmin] - step, t[kmin] + step)
    out = np.full((n, 2), np.nan)
    for j, (lo, hi) in enumerate(((tmin, tmax + TWO_PI * (tmax < tmin)),
                                   (tmax, tmin + TWO_PI * (tmin < tmax)))):
        glo, ghi = g(lo), g(hi)
        has = (glo > 0) != (ghi > 0)
        lo, hi = lo.copy(), hi.copy()
        for _ in range(46):  # bracket below 2 pi / 2**46 = 9e-14 rad
            mid = 0.5 * (lo + hi)
            gm = g(mid)
            same = (gm > 0) == (glo > 0)
            lo, glo, hi = np.where(same, mid, lo), np.where(same, gm, glo), np.where(same, hi, mid)
        tt = np.mod(0.5 * (lo + hi), TWO_PI)
        out[:, j] = np.where(has, _length(tt, a, geo, r, word), np.nan)
    return out


def _length(tt, a, geo, r, word):
    _, geo = _word_g(tt, *geo, r, word)
    s1 = SIGN[word[0]]
    if word[1] == "S":
        h, px, py, c3x, c3y = geo
        p = np.cos(h) * (c3x - px) + np.sin(h) * (c3y - py)
        q = np.mod(SIGN[word[2]] * (a[5] - h), TWO_PI)
        segs = (r * tt, p, r * q)
        ok = p >= -1e-9 * r
    else:
        h, px, py, c2x, c2y, c3x, c3y = geo
        s2 = -s1
        mx, my = 0.5 * (c2x + c3x), 0.5 * (c2y + c3y)
        m = np.mod(s2 * (np.arctan2(my - c2y, mx - c2x) - np.arctan2(py - c2y, px - c2x)), TWO_PI)
        q = np.mod(s1 * (a[5] - (h + s2 * m)), TWO_PI)
        segs = (r * tt, r * m, r * q)
        ok = np.ones(tt.shape, bool)
    ex, ey, eth = compose(a[0], a[1], a[2], word, segs, r)
    dth = np.abs(np.angle(np.exp(1j * (eth - a[5]))))
    ok &= (np.hypot(ex - a[3], ey - a[4]) < 1e-6 * r) & (dth < 1e-8)
    return np.where(ok, segs[0] + np.maximum(segs[1], 0.0) + segs[2], np.nan)


def exhaustive_min(x0, y0, th0, x1, y1, th1, r, words, grid=32):
    """Per word, the shortest path found by the search (N, len(words)), NaN where none."""
    cols = []
    for w in words:
        c = word_candidates(x0, y0, th0, x1, y1, th1, r, w, grid)
        c = np.where(np.isnan(c), np.inf, c).min(axis=1)
        cols.append(np.where(np.isinf(c), np.nan, c))
    return np.stack(cols, axis=1)
