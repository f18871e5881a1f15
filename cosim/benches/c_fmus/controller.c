/* SphereController's sample in plain C, for the floor of scripts/bench_floor.py: the paper's
 * four-state law (shunting model per error, the pseudo-inverse of the tracked Jacobian, the motor
 * limiter) on the circle reference, noise-free, with the value references of the real FMU. One
 * sample per fmi2DoStep, taken at the step's start from the inputs of that time; sphere-math's
 * sin/cos (sphere_trig.h). */
#include <math.h>
#include "sphere_trig.h"

#define N_REAL 49
#define N_INTEGER 2
#define OUTPUTS_DEPEND_ON_INPUTS 1
enum {
    R, A, B, D, FX, FY, FPSI, FBETA, M1_SPEED, M1_ACCEL, M2_SPEED, M2_ACCEL, M1_SPEED0, M2_SPEED0,
    NOISE_SIGMA, CIRCLE_CX = 19, CIRCLE_CY, CIRCLE_RADIUS, CIRCLE_RATE, CIRCLE_PHASE, Q = 24,
    OUT = 36 /* motor1_speed, motor2_speed, 2 commands, 4 references, 4 errors, position_error */
};
typedef struct {
    double vs[4], motor[2], last;
    int sampled;
    double lean; /* the circle's reference lean, fixed by the parameters */
    double next_vs[4], next_motor[2], pending_time;
    int pending;
} Model;
#ifdef FLOOR_FMI3
#include "fmi3_floor.h"
#else
#include "fmi2_floor.h"
#endif

static void model_defaults(Instance *s) {
    double *v = s->real;
    v[R] = 0.3; v[A] = 10.0; v[B] = 1.0; v[D] = 1.0;
    v[FX] = 1.5; v[FY] = 1.5; v[FPSI] = 1.0; v[FBETA] = 5.0;
    v[M1_SPEED] = 3.0; v[M1_ACCEL] = 5.0; v[M2_SPEED] = 1.0; v[M2_ACCEL] = 2.0;
    v[CIRCLE_RADIUS] = 2.0; v[CIRCLE_RATE] = 0.15;
    s->integer[1] = 2;
}

static void model_start(Instance *s) {
    memset(&s->model, 0, sizeof s->model);
    s->model.motor[0] = s->real[M1_SPEED0];
    s->model.motor[1] = s->real[M2_SPEED0];
    double rate = s->real[CIRCLE_RATE];
    s->model.lean = ((rate > 0) - (rate < 0)) * atan(s->real[R] / s->real[CIRCLE_RADIUS]);
}

static double wrap(double a) {
    if (a > -M_PI && a <= M_PI) return a;
    double w = a - 2.0 * M_PI * floor((a + M_PI) / (2.0 * M_PI));
    return w <= -M_PI ? w + 2.0 * M_PI : w;
}

static double limit(double previous, double command, double max_speed, double max_accel, double dt) {
    double dw = max_accel * dt, v = fmin(fmax(command, previous - dw), previous + dw);
    return fmin(fmax(v, -max_speed), max_speed);
}

static void model_outputs(Instance *s) {
    double *v = s->real, t = s->time;
    Model *m = &s->model;
    double dt = m->sampled ? fmax(t - m->last, 0.0) : 0.0;
    /* The circle, counter-clockwise for a positive rate, leaning into the turn. */
    double rate = v[CIRCLE_RATE], radius = v[CIRCLE_RADIUS], sg = (rate > 0) - (rate < 0);
    double th = v[CIRCLE_PHASE] + rate * t, st, ct;
    sin_cos(th, &st, &ct);
    double q_ref[4] = {v[CIRCLE_CX] + radius * ct, v[CIRCLE_CY] + radius * st, th + M_PI_2 + sg * M_PI_2,
                       m->lean};
    double dq_ref[4] = {-radius * rate * st, radius * rate * ct, rate, 0.0};
    double f[4] = {v[FX], v[FY], v[FPSI], v[FBETA]}, e[4], rhs[4];
    for (int i = 0; i < 4; i++) {
        e[i] = q_ref[i] - v[Q + i];
        if (i == 2) e[i] = wrap(e[i]);
        double x = f[i] * e[i], a = v[A] + fabs(x), vs = m->vs[i];
        if (a != 0.0) {
            double v_inf = (v[B] * fmax(x, 0.0) - v[D] * fmax(-x, 0.0)) / a;
            vs = v_inf + (vs - v_inf) * exp(-a * dt);
        }
        m->next_vs[i] = vs;
        rhs[i] = dq_ref[i] + vs;
    }
    double psi = v[Q + 2], beta = v[Q + 3], r = v[R];
    double sp, cp, sb, cb;
    sin_cos(psi, &sp, &cp);
    sin_cos(beta, &sb, &cb);
    double n1 = 1.0 / (r * r * cb * cb + sb * sb), n2 = 1.0 / (1.0 + r * r);
    double cmd[2] = {n1 * (r * sp * cb * rhs[0] - r * cp * cb * rhs[1] + sb * rhs[2]),
                     n2 * (r * cp * rhs[0] + r * sp * rhs[1] + rhs[3])};
    m->next_motor[0] = limit(m->motor[0], cmd[0], v[M1_SPEED], v[M1_ACCEL], dt);
    m->next_motor[1] = limit(m->motor[1], cmd[1], v[M2_SPEED], v[M2_ACCEL], dt);
    m->pending = 1;
    m->pending_time = t;
    double out[13] = {m->next_motor[0], m->next_motor[1], cmd[0], cmd[1], q_ref[0], q_ref[1], q_ref[2], q_ref[3],
                      e[0], e[1], e[2], e[3], sqrt(e[0] * e[0] + e[1] * e[1])};
    memcpy(&v[OUT], out, sizeof out);
}

static void model_step(Instance *s, double t, double h) {
    (void)h;
    Model *m = &s->model;
    if (!m->pending || m->pending_time != t) {
        s->time = t;
        model_outputs(s);
    }
    memcpy(m->vs, m->next_vs, sizeof m->vs);
    memcpy(m->motor, m->next_motor, sizeof m->motor);
    m->last = t;
    m->sampled = 1;
    m->pending = 0;
}
