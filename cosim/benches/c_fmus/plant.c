/* SpherePlant's Co-Simulation step in plain C, for the floor of scripts/bench_floor.py: the exact
 * zero-order-hold step of sphere-math's kinematics (Gauss-Legendre panels for the lean's effect on
 * the heading, the lean stop inside the step, compensated sums), with the value references of the
 * real FMU and sphere-math's sin/cos (sphere_trig.h). */
#include <math.h>
#include "sphere_trig.h"

#define N_REAL 21
#define N_INTEGER 1
#define OUTPUTS_DEPEND_ON_INPUTS 0
enum { R, BETA_MAX, X0, Y0, PSI0, BETA0, PHI0, U1, U2, SLIP_VX, SLIP_VY, X };
typedef struct { double sum[5], compensation[5]; } Model;
#ifdef FLOOR_FMI3
#include "fmi3_floor.h"
#else
#include "fmi2_floor.h"
#endif

static void model_defaults(Instance *s) {
    s->real[R] = 0.3;
    s->real[BETA_MAX] = 1.2;
}

static void model_outputs(Instance *s) {
    for (int i = 0; i < 5; i++) s->real[X + i] = s->model.sum[i] + s->model.compensation[i];
}

static void model_start(Instance *s) {
    for (int i = 0; i < 5; i++) {
        s->model.sum[i] = s->real[X0 + i];
        s->model.compensation[i] = 0.0;
    }
    model_outputs(s);
}

static double sinc(double x, double sin_x) {
    if (fabs(x) < 1e-4) {
        double x2 = x * x;
        return 1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0));
    }
    return sin_x / x;
}

typedef void (*SinCos)(double, double *, double *);

/* The heading's change after s with the lean moving at u2 from (sin, cos), and sin/cos of half of u2 s. */
static inline double psi_increment(double sl, double cl, double u1, double u2, double s, double *sh, double *ch,
                                   SinCos sc) {
    double half = 0.5 * u2 * s;
    sc(half, sh, ch);
    double sin_mid = sl * *ch + cl * *sh;
    return u1 * s * sin_mid * sinc(half, *sh);
}

static const double GL3[2][2] = {{0.0, 8.0 / 9.0}, {0.7745966692414834, 5.0 / 9.0}};
static const double GL5[3][2] = {{0.0, 0.5688888888888889}, {0.5384693101056831, 0.4786286704993665},
                                 {0.906179845938664, 0.2369268850561891}};
static const double GL8[4][2] = {{0.1834346424956498, 0.362683783378362}, {0.525532409916329, 0.3137066458778873},
                                 {0.7966664774136267, 0.2223810344533745}, {0.9602898564975363, 0.1012285362903763}};

static inline void integrand(double sl, double cl, double u1, double u2, double s, double w, double *re, double *im,
                             SinCos sc) {
    double sh, ch, sd, cd;
    double d = psi_increment(sl, cl, u1, u2, s, &sh, &ch, sc);
    sc(d, &sd, &cd);
    double cb = cl * (1.0 - 2.0 * sh * sh) - sl * (2.0 * sh * ch);
    *re += w * (u2 * cd + u1 * cb * sd);
    *im += w * (u2 * sd - u1 * cb * cd);
}

static inline void panels(double sl, double cl, double u1, double u2, double tau, const double (*rule)[2],
                          int points, int count, double *re, double *im, SinCos sc) {
    double width = tau / count;
    *re = *im = 0.0;
    for (int k = 0; k < count; k++) {
        double mid = (k + 0.5) * width, half = 0.5 * width;
        for (int p = 0; p < points; p++) {
            double x = rule[p][0], w = rule[p][1] * half;
            if (x == 0.0) {
                integrand(sl, cl, u1, u2, mid, w, re, im, sc);
            } else {
                integrand(sl, cl, u1, u2, mid - x * half, w, re, im, sc);
                integrand(sl, cl, u1, u2, mid + x * half, w, re, im, sc);
            }
        }
    }
}

static void segment(double psi0, double beta0, double u1, double u2, double radius, double tau, double d[3]) {
    double sl, cl, re, im;
    sin_cos(beta0, &sl, &cl);
    if (u2 == 0.0) {
        double half = 0.5 * u1 * sl * tau, sh, ch;
        sin_cos(half, &sh, &ch);
        double amplitude = u1 * cl * tau * sinc(half, sh);
        re = amplitude * sh;
        im = -amplitude * ch;
    } else {
        double theta = (fabs(u1) + fabs(u2)) * tau;
        if (theta <= 0.02) panels(sl, cl, u1, u2, tau, GL3, 2, 1, &re, &im, tiny_sin_cos);
        else if (theta <= 0.2) panels(sl, cl, u1, u2, tau, GL5, 3, 1, &re, &im, small_sin_cos);
        else panels(sl, cl, u1, u2, tau, GL8, 4, (int)fmin(ceil(theta), 1000.0), &re, &im, sin_cos);
    }
    double sp, cp, sh, ch;
    sin_cos(psi0, &sp, &cp);
    d[0] = radius * (cp * re - sp * im);
    d[1] = radius * (sp * re + cp * im);
    d[2] = psi_increment(sl, cl, u1, u2, tau, &sh, &ch, sin_cos);
}

static void model_step(Instance *s, double t, double h) {
    (void)t;
    double *v = s->real, p[5];
    for (int i = 0; i < 5; i++) p[i] = s->model.sum[i] + s->model.compensation[i];
    double radius = v[R], beta_max = v[BETA_MAX], u1 = v[U1], u2 = v[U2];
    if ((p[3] >= beta_max && u2 > 0.0) || (p[3] <= -beta_max && u2 < 0.0)) u2 = 0.0;
    double stop = copysign(beta_max, u2), to_stop = u2 != 0.0 ? (stop - p[3]) / u2 : INFINITY;
    double d[5], a[3], b[3];
    if (to_stop < h) {
        segment(p[2], p[3], u1, u2, radius, to_stop, a);
        segment(p[2] + a[2], stop, u1, 0.0, radius, h - to_stop, b);
        d[0] = a[0] + b[0]; d[1] = a[1] + b[1]; d[2] = a[2] + b[2]; d[3] = stop - p[3];
    } else {
        segment(p[2], p[3], u1, u2, radius, h, a);
        d[0] = a[0]; d[1] = a[1]; d[2] = a[2]; d[3] = u2 * h;
    }
    d[0] += v[SLIP_VX] * h;
    d[1] += v[SLIP_VY] * h;
    d[4] = u1 * h;
    for (int i = 0; i < 5; i++) {
        double sum = s->model.sum[i], x = d[i], total = sum + x;
        s->model.compensation[i] += fabs(sum) >= fabs(x) ? (sum - total) + x : (x - total) + sum;
        s->model.sum[i] = total;
    }
    double beta = s->model.sum[3] + s->model.compensation[3];
    if (fabs(beta) > beta_max) {
        s->model.sum[3] = copysign(beta_max, beta);
        s->model.compensation[3] = 0.0;
    }
    model_outputs(s);
}
