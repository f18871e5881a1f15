/* sphere-math's sin/cos (trig.rs) in C, so that the floor's FMUs do the same arithmetic as ours:
 * Taylor series evaluated in Estrin's scheme, Cody-Waite reduction by pi/2, libm beyond 1e8. */
#include <math.h>
#include <stdint.h>
#include <string.h>

static const double SIN_C[8] = {-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0, -1.0 / 39916800.0,
                                1.0 / 6227020800.0, -1.0 / 1307674368000.0, 1.0 / 355687428096000.0};
static const double COS_C[9] = {-1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0,
                                1.0 / 479001600.0, -1.0 / 87178291200.0, 1.0 / 20922789888000.0,
                                -1.0 / 6402373705728000.0};

static inline double polynomial(double z, const double *c, int n) {
    double level[16];
    memcpy(level, c, (size_t)n * sizeof *c);
    double power = z;
    while (n > 1) {
        int half = (n + 1) / 2;
        for (int j = 0; j < half; j++) {
            double high = 2 * j + 1 < n ? level[2 * j + 1] : 0.0;
            level[j] = level[2 * j] + high * power;
        }
        n = half;
        power *= power;
    }
    return level[0];
}

static inline void series(double x, int ns, int nc, double *s, double *c) {
    double z = x * x;
    *s = x + x * z * polynomial(z, SIN_C, ns);
    *c = 1.0 + z * polynomial(z, COS_C, nc);
}

static inline void tiny_sin_cos(double x, double *s, double *c) { series(x, 3, 4, s, c); }
static inline void small_sin_cos(double x, double *s, double *c) { series(x, 5, 6, s, c); }

static inline void sin_cos(double x, double *s, double *c) {
    if (x == 0.0) { *s = x; *c = 1.0; return; }
    if (fabs(x) <= 0.25) { series(x, 5, 6, s, c); return; }
    if (fabs(x) <= M_PI_4) { series(x, 8, 9, s, c); return; }
    if (isnan(x) || fabs(x) >= 1e8) { *s = sin(x); *c = cos(x); return; }
    uint64_t bits;
    double half_pi = M_PI_2;
    memcpy(&bits, &half_pi, sizeof bits);
    bits &= ~((UINT64_C(1) << 27) - 1);
    double hi;
    memcpy(&hi, &bits, sizeof hi);
    double mid = M_PI_2 - hi, lo = 6.123233995736766e-17, rounder = 6755399441055744.0;
    double k = (x * M_2_PI + rounder) - rounder;
    double r = ((x - k * hi) - k * mid) - k * lo, rs, rc;
    series(r, 8, 9, &rs, &rc);
    switch ((int64_t)k & 3) {
    case 0: *s = rs; *c = rc; break;
    case 1: *s = rc; *c = -rs; break;
    case 2: *s = -rs; *c = -rc; break;
    default: *s = -rc; *c = rs; break;
    }
}
