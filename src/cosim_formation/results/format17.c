/* Rows of float64 as CSV text, each number as Python's '%.17g' % x writes it.
 *
 * 17 significant digits, correctly rounded (ties to even), in the %g layout without
 * trailing zeros: fixed notation for decimal exponents -4 .. 16, else d.ddde+XX.
 * The digits come from exact integer arithmetic (unsigned __int128) for
 * 1e-15 <= |x| < 1e17, where x * 10^(16 - X) = m * 5^s * 2^(e + s) needs at most 127
 * bits; outside that range from snprintf("%.16e"), which the C library rounds exactly.
 * inf, -inf and every NaN are written "inf", "-inf" and "nan", as Python does.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef unsigned __int128 u128;

static const uint64_t TEN16 = 10000000000000000ULL;  /* 10^16 */
static const uint64_t TEN17 = 100000000000000000ULL; /* 10^17 */

static u128 POW5[32];
static int pow5_ready = 0;

/* round(m * 10^s * 2^e), exactly, ties to even, and its floor in *low; s in [0, 31];
 * 0 when it does not fit */
static uint64_t scaled(uint64_t m, int e, int s, uint64_t *low) {
    if (!pow5_ready) {
        POW5[0] = 1u;
        for (int i = 1; i < 32; i++) POW5[i] = POW5[i - 1] * 5u;
        pow5_ready = 1;
    }
    u128 n = (u128)m * POW5[s];
    int shift = e + s;
    if (shift >= 0) {
        if (shift > 10) return 0;
        n <<= shift;
        *low = (uint64_t)n;
        return n >= (u128)TEN17 * 10u ? 0 : (uint64_t)n;
    }
    shift = -shift;
    if (shift >= 127) return 0;
    u128 q = n >> shift;
    u128 rem = n - (q << shift);
    u128 half = (u128)1 << (shift - 1);
    *low = (uint64_t)q;
    if (rem > half || (rem == half && (q & 1u))) q += 1u;
    return (uint64_t)q;
}

/* the 17 digits of |x| (x finite, nonzero) into d, its decimal exponent into *exp10 */
static void digits17(double x, char d[17], int *exp10) {
    double a = fabs(x);
    if (a >= 1e-15 && a < 1e17) {
        uint64_t bits;
        memcpy(&bits, &a, sizeof bits);
        int be = (int)((bits >> 52) & 0x7ff);
        uint64_t m = bits & ((1ULL << 52) - 1);
        int e;
        if (be == 0) {
            e = -1074;
        } else {
            m |= 1ULL << 52;
            e = be - 1075;
        }
        int X = (int)floor(log10(a));   /* off by one at most: set right below */
        for (int tries = 0; tries < 4; tries++) {
            int s = 16 - X;
            if (s < 0 || s > 31) break;
            uint64_t low = 0;
            uint64_t D = scaled(m, e, s, &low);
            if (D == 0) break;
            if (low >= TEN17) { X += 1; continue; }  /* 10^X <= |x| < 10^(X+1) */
            if (low < TEN16) { X -= 1; continue; }
            if (D == TEN17) { D = TEN16; X += 1; }  /* rounded up to the next decade */
            uint32_t lo = (uint32_t)(D % 100000000u), hi = (uint32_t)(D / 100000000u);
            for (int i = 16; i >= 9; i--) { d[i] = (char)('0' + lo % 10u); lo /= 10u; }
            for (int i = 8; i >= 0; i--) { d[i] = (char)('0' + hi % 10u); hi /= 10u; }
            *exp10 = X;
            return;
        }
    }
    char buf[40];
    snprintf(buf, sizeof buf, "%.16e", a);
    d[0] = buf[0];
    memcpy(d + 1, buf + 2, 16);
    *exp10 = atoi(buf + 19);
}

/* one number as '%.17g'; returns the characters written (at most 24) */
static int format17(double x, char *out) {
    char *p = out;
    if (isnan(x)) { memcpy(p, "nan", 3); return 3; }
    if (signbit(x)) *p++ = '-';
    if (isinf(x)) { memcpy(p, "inf", 3); return (int)(p - out) + 3; }
    if (x == 0.0) { *p++ = '0'; return (int)(p - out); }
    char d[17];
    int X;
    digits17(x, d, &X);
    int last = 16;
    while (last > 0 && d[last] == '0') last--;   /* the last digit kept */
    if (X >= -4 && X < 17) {
        if (X >= 0) {
            for (int i = 0; i <= X; i++) *p++ = d[i];
            if (last > X) {
                *p++ = '.';
                for (int i = X + 1; i <= last; i++) *p++ = d[i];
            }
        } else {
            *p++ = '0';
            *p++ = '.';
            for (int i = 0; i < -X - 1; i++) *p++ = '0';
            for (int i = 0; i <= last; i++) *p++ = d[i];
        }
    } else {
        *p++ = d[0];
        if (last > 0) {
            *p++ = '.';
            for (int i = 1; i <= last; i++) *p++ = d[i];
        }
        *p++ = 'e';
        *p++ = X < 0 ? '-' : '+';
        int ax = X < 0 ? -X : X;
        if (ax >= 100) *p++ = (char)('0' + ax / 100);
        *p++ = (char)('0' + (ax / 10) % 10);
        *p++ = (char)('0' + ax % 10);
    }
    return (int)(p - out);
}

/* rows x cols doubles (C order) as CSV lines into out (room for rows * cols * 25 bytes);
 * returns the bytes written */
long cf_format_rows(const double *data, long rows, long cols, char *out) {
    char *p = out;
    for (long r = 0; r < rows; r++) {
        const double *row = data + r * cols;
        for (long c = 0; c < cols; c++) {
            p += format17(row[c], p);
            *p++ = c + 1 < cols ? ',' : '\n';
        }
    }
    return (long)(p - out);
}
