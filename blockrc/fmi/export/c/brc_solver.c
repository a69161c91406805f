/* brc_solver.c -- Dormand-Prince 5(4) with dense output, and fixed-step RK4.
 * Compiled only as part of fmu.c (on its own this file is empty). */
#ifdef BRC_UNITY_BUILD
#include <math.h>
#include <string.h>
#include "brc_solver.h"

#define BRC_MAX_STEPS 10000000LL

/* Dormand & Prince (1980), RK5(4)7M: nodes, stages, 5th-order weights (= last
   stage row, FSAL), the difference to the embedded 4th-order weights, and the
   coefficients of the 4th-order continuous extension (Hairer, Norsett & Wanner,
   Solving ODEs I, Sec. II.6). */
static const double C2 = 1.0 / 5, C3 = 3.0 / 10, C4 = 4.0 / 5, C5 = 8.0 / 9;
static const double A21 = 1.0 / 5;
static const double A31 = 3.0 / 40, A32 = 9.0 / 40;
static const double A41 = 44.0 / 45, A42 = -56.0 / 15, A43 = 32.0 / 9;
static const double A51 = 19372.0 / 6561, A52 = -25360.0 / 2187, A53 = 64448.0 / 6561, A54 = -212.0 / 729;
static const double A61 = 9017.0 / 3168, A62 = -355.0 / 33, A63 = 46732.0 / 5247, A64 = 49.0 / 176,
                    A65 = -5103.0 / 18656;
static const double B1 = 35.0 / 384, B3 = 500.0 / 1113, B4 = 125.0 / 192, B5 = -2187.0 / 6784, B6 = 11.0 / 84;
static const double E1 = 71.0 / 57600, E3 = -71.0 / 16695, E4 = 71.0 / 1920, E5 = -17253.0 / 339200,
                    E6 = 22.0 / 525, E7 = -1.0 / 40;
static const double D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
                    D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
                    D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;


/* Dense output of the DOPRI5 step [t0, t0 + h] at theta in [0, 1]. */
static void dopri_dense(const BrcSolver *s, double h, const double *x0, const double *x1, double theta,
                        double *out) {
    double t1 = 1.0 - theta;
    for (int i = 0; i < s->n; i++) {
        double dx = x1[i] - x0[i];
        double bspl = h * s->k[0][i] - dx;
        double r4 = dx - h * s->k[6][i] - bspl;
        double r5 = h * (D1 * s->k[0][i] + D3 * s->k[2][i] + D4 * s->k[3][i] + D5 * s->k[4][i] +
                         D6 * s->k[5][i] + D7 * s->k[6][i]);
        out[i] = x0[i] + theta * (dx + t1 * (bspl + theta * (r4 + t1 * r5)));
    }
}

/* Cubic Hermite on [t0, t0 + h] from the end values and slopes f0 = k[0], f1 = k[6]. */
static void hermite_dense(const BrcSolver *s, double h, const double *x0, const double *x1, double theta,
                          double *out) {
    double t2 = theta * theta, t3 = t2 * theta;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + theta, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    for (int i = 0; i < s->n; i++)
        out[i] = h00 * x0[i] + h10 * h * s->k[0][i] + h01 * x1[i] + h11 * h * s->k[6][i];
}

static int all_finite(const double *x, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Hand the requested outputs inside (t0, t1] to the dense output. */
static void emit(BrcSolver *s, int dense_kind, double t0, double h, const double *x0, const double *x1,
                 const double *times, int n_out, int *next, double *out, int last) {
    while (*next < n_out && (times[*next] <= t0 + h || last)) {
        double *dst = out + (size_t)(*next) * s->n;
        double theta = h > 0 ? (times[*next] - t0) / h : 1.0;
        if (theta >= 1.0 || (last && times[*next] >= t0 + h)) {
            memcpy(dst, x1, sizeof(double) * s->n);
        } else if (theta <= 0.0) {
            memcpy(dst, x0, sizeof(double) * s->n);
        } else if (dense_kind == 0) {
            dopri_dense(s, h, x0, x1, theta, dst);
        } else {
            hermite_dense(s, h, x0, x1, theta, dst);
        }
        (*next)++;
    }
}

static double error_norm(const BrcSolver *s, const double *x0, const double *x1, const double *err) {
    double sum = 0.0;
    for (int i = 0; i < s->n; i++) {
        double sc = s->atol + s->rtol * fmax(fabs(x0[i]), fabs(x1[i]));
        double r = err[i] / sc;
        sum += r * r;
    }
    return sqrt(sum / (s->n > 0 ? s->n : 1));
}

static int dopri5(BrcSolver *s, brc_rhs_fn f, void *ctx, double ta, double tb, double *x, const double *times,
                  int n_out, double *out) {
    int n = s->n, next = 0;
    double **k = s->k, *y = s->ytmp, *x1 = s->y1, *e = s->yerr;
    double t = ta, span = tb - ta;
    emit(s, 0, ta, 0.0, x, x, times, n_out, &next, out, 0); /* outputs at ta */
    if (span <= 0) return 0;
    if (f(ctx, t, x, k[0])) return -1;
    double h = *s->h_next;
    if (!(h > 0)) { /* initial step from the scales of x and x' */
        double d0 = 0, d1 = 0;
        for (int i = 0; i < n; i++) {
            double sc = s->atol + s->rtol * fabs(x[i]);
            d0 += (x[i] / sc) * (x[i] / sc);
            d1 += (k[0][i] / sc) * (k[0][i] / sc);
        }
        d0 = sqrt(d0 / n);
        d1 = sqrt(d1 / n);
        h = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    }
    h = fmin(h, span);
    long long steps = 0;
    int rejected_last = 0;
    while (t < tb) {
        if (++steps > BRC_MAX_STEPS) return -3;
        int last = 0;
        if (t + h >= tb || t + 1.01 * h >= tb) { h = tb - t; last = 1; }
        if (h <= 1e-14 * fmax(1.0, fabs(t))) return -2;
        for (int i = 0; i < n; i++) y[i] = x[i] + h * A21 * k[0][i];
        if (f(ctx, t + C2 * h, y, k[1])) return -1;
        for (int i = 0; i < n; i++) y[i] = x[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        if (f(ctx, t + C3 * h, y, k[2])) return -1;
        for (int i = 0; i < n; i++) y[i] = x[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        if (f(ctx, t + C4 * h, y, k[3])) return -1;
        for (int i = 0; i < n; i++)
            y[i] = x[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        if (f(ctx, t + C5 * h, y, k[4])) return -1;
        for (int i = 0; i < n; i++)
            y[i] = x[i] + h * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] + A65 * k[4][i]);
        double t_new = last ? tb : t + h;
        if (f(ctx, t_new, y, k[5])) return -1;
        for (int i = 0; i < n; i++)
            x1[i] = x[i] + h * (B1 * k[0][i] + B3 * k[2][i] + B4 * k[3][i] + B5 * k[4][i] + B6 * k[5][i]);
        if (f(ctx, t_new, x1, k[6])) return -1;
        for (int i = 0; i < n; i++)
            e[i] = h * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i] + E7 * k[6][i]);
        double err = error_norm(s, x, x1, e);
        if (!isfinite(err)) err = 1e10;
        double fac = err > 0 ? 0.9 * pow(err, -0.2) : 5.0;
        if (err <= 1.0) {
            (*s->n_steps)++;
            emit(s, 0, t, h, x, x1, times, n_out, &next, out, last);
            memcpy(x, x1, sizeof(double) * n);
            memcpy(k[0], k[6], sizeof(double) * n); /* first same as last */
            t = t_new;
            double grow = rejected_last ? 1.0 : 5.0;
            rejected_last = 0;
            double h_new = h * fmin(grow, fmax(0.2, fac));
            if (!last) *s->h_next = h_new;
            else if (h_new > *s->h_next || !(*s->h_next > 0)) *s->h_next = h_new;
            h = h_new;
        } else {
            (*s->n_rejected)++;
            rejected_last = 1;
            h *= fmax(0.2, fmin(1.0, fac));
        }
    }
    return all_finite(x, n) ? 0 : -4;
}

static int rk4(BrcSolver *s, brc_rhs_fn f, void *ctx, double ta, double tb, double *x, const double *times,
               int n_out, double *out) {
    int n = s->n, next = 0;
    double **k = s->k, *y = s->ytmp, *x1 = s->y1;
    emit(s, 1, ta, 0.0, x, x, times, n_out, &next, out, 0);
    double span = tb - ta;
    if (span <= 0) return 0;
    long long m = (long long)ceil(span / s->fixed_step - 1e-9);
    if (m < 1) m = 1;
    double h = span / (double)m;
    if (f(ctx, ta, x, k[0])) return -1;
    for (long long j = 0; j < m; j++) {
        double t = ta + h * (double)j, t1 = (j == m - 1) ? tb : ta + h * (double)(j + 1);
        for (int i = 0; i < n; i++) y[i] = x[i] + 0.5 * h * k[0][i];
        if (f(ctx, t + 0.5 * h, y, k[1])) return -1;
        for (int i = 0; i < n; i++) y[i] = x[i] + 0.5 * h * k[1][i];
        if (f(ctx, t + 0.5 * h, y, k[2])) return -1;
        for (int i = 0; i < n; i++) y[i] = x[i] + h * k[2][i];
        if (f(ctx, t1, y, k[3])) return -1;
        for (int i = 0; i < n; i++) x1[i] = x[i] + h / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
        if (f(ctx, t1, x1, k[6])) return -1;
        (*s->n_steps)++;
        emit(s, 1, t, h, x, x1, times, n_out, &next, out, j == m - 1);
        memcpy(x, x1, sizeof(double) * n);
        memcpy(k[0], k[6], sizeof(double) * n);
    }
    return all_finite(x, n) ? 0 : -4;
}

static int brc_integrate(BrcSolver *s, brc_rhs_fn f, void *ctx, double ta, double tb, double *x, const double *times,
                  int n_out, double *out) {
    return s->method == 1 ? rk4(s, f, ctx, ta, tb, x, times, n_out, out)
                          : dopri5(s, f, ctx, ta, tb, x, times, n_out, out);
}

#endif /* BRC_UNITY_BUILD */
