/* The time-function terms; see timefn_core.h. */
#include "timefn_core.h"

#include <math.h>
#include <stddef.h>

static int active(double t, double start, double eps) { return t >= start - eps; }

double tf_interp(double x, const double *xp, const double *fp, int n) {
    int lo = 0, hi = n - 1;
    double slope, y;
    if (n == 1) return fp[0];
    if (isnan(x)) return x;
    if (x < xp[0]) return fp[0];
    if (x >= xp[n - 1]) return fp[n - 1];
    while (hi - lo > 1) { /* xp[lo] <= x < xp[hi] */
        int mid = lo + (hi - lo) / 2;
        if (x < xp[mid]) hi = mid;
        else lo = mid;
    }
    if (xp[lo] == x) return fp[lo];
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo]);
    y = slope * (x - xp[lo]) + fp[lo];
    if (isnan(y)) { /* as numpy: a NaN one way, try the other */
        y = slope * (x - xp[lo + 1]) + fp[lo + 1];
        if (isnan(y) && fp[lo] == fp[lo + 1]) y = fp[lo];
    }
    return y;
}

double tf_value(int kind, const double *p, int knots, double t, double eps) {
    double end;
    switch (kind) {
    case TF_STEP: /* value, start, duration */
        if (!active(t, p[1], eps)) return 0.0;
        if (active(t, p[1] + p[2], eps)) return 0.0;
        return p[0];
    case TF_RAMP: /* slope, start, stop */
        if (!active(t, p[1], eps)) return 0.0;
        end = p[2] < t ? p[2] : t; /* Python's min(t, stop) */
        return p[0] * (end - p[1]);
    case TF_SINE: /* amplitude, omega, phase, bias, start */
        if (!active(t, p[4], eps)) return 0.0;
        return p[3] + p[0] * sin(p[1] * (t - p[4]) + p[2]);
    case TF_WAYPOINTS:
        return tf_interp(t, p, p + knots, knots);
    default:
        return 0.0;
    }
}

double tf_rate(int kind, const double *p, int knots, double t, double eps) {
    int i;
    switch (kind) {
    case TF_RAMP:
        if (!active(t, p[1], eps) || active(t, p[2], eps)) return 0.0;
        return p[0];
    case TF_SINE:
        if (!active(t, p[4], eps)) return 0.0;
        return p[0] * p[1] * cos(p[1] * (t - p[4]) + p[2]);
    case TF_WAYPOINTS: /* the segment that starts at or before t + eps */
        for (i = 0; i < knots && p[i] <= t + eps; i++) {}
        i -= 1;
        if (i < 0 || i >= knots - 1) return 0.0;
        return (p[knots + i + 1] - p[knots + i]) / (p[i + 1] - p[i]);
    default: /* a step is constant between its switches */
        return 0.0;
    }
}

/* A time: finite, or +inf (never). */
static int is_time(double x) { return !isnan(x) && x != -HUGE_VAL; }

const char *tf_check(int kind, const double *p, int knots, int *bad) {
    int i;
    switch (kind) {
    case TF_STEP:
        if (!isfinite(p[0])) return *bad = 0, "must be finite";
        if (!is_time(p[1])) return *bad = 1, "must be a time (finite or +inf)";
        if (!(p[2] >= 0.0)) return *bad = 2, "must be >= 0 (+inf: a step)";
        return NULL;
    case TF_RAMP:
        if (!isfinite(p[0])) return *bad = 0, "must be finite";
        if (!is_time(p[1])) return *bad = 1, "must be a time (finite or +inf)";
        if (!(p[2] >= p[1])) return *bad = 2, "must be >= the ramp's start (+inf: never held)";
        return NULL;
    case TF_SINE:
        for (i = 0; i < 4; i++)
            if (!isfinite(p[i])) return *bad = i, "must be finite";
        if (!(p[1] >= 0.0)) return *bad = 1, "must be >= 0";
        if (!is_time(p[4])) return *bad = 4, "must be a time (finite or +inf)";
        return NULL;
    case TF_WAYPOINTS:
        for (i = 0; i < 2 * knots; i++)
            if (!isfinite(p[i])) return *bad = i, "must be finite";
        for (i = 1; i < knots; i++)
            if (!(p[i] > p[i - 1])) return *bad = i, "must be after the knot before it";
        return NULL;
    default:
        return *bad = 0, "is of an unknown term kind";
    }
}
