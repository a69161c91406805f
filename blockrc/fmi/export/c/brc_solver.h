/* brc_solver.h -- embedded ODE solvers of blockrc co-simulation FMUs.
 *
 * brc_integrate advances x' = f(t, x) from ta to tb (landing exactly on tb) and
 * returns the state at requested output times inside [ta, tb] from the solver's
 * dense output:
 *   solver 0: Dormand-Prince 5(4), adaptive step with error control
 *             (err = rms(e_i / (atol + rtol max(|x0_i|, |x1_i|))) <= 1) and its
 *             4th-order continuous extension;
 *   solver 1: classical RK4 with a fixed step (at most `fixed_step`, evenly
 *             dividing the interval) and cubic Hermite dense output.
 */
#ifndef BRC_SOLVER_H
#define BRC_SOLVER_H

struct BrcSolverWork;

/* f(ctx, t, x, xdot) returns 0 on success. */
typedef int (*brc_rhs_fn)(void *ctx, double t, const double *x, double *xdot);

typedef struct {
    int n;
    int method;                /* 0 DOPRI5, 1 RK4 */
    double rtol, atol, fixed_step;
    double *h_next;            /* in: first trial step (<= 0: estimate); out: next step */
    long long *n_steps, *n_rejected;
    double *k[7], *ytmp, *yerr, *y1;  /* n doubles each */
} BrcSolver;

/* Integrate x (in/out) from ta to tb. Output times `times[0..n_out)` ascending in
   [ta, tb]; the states go to out[j * n ...]. Returns 0, or -1 (rhs failed),
   -2 (step size underflow), -3 (too many steps), -4 (non-finite state). */
static int brc_integrate(BrcSolver *s, brc_rhs_fn f, void *ctx, double ta, double tb, double *x,
                  const double *times, int n_out, double *out);

#endif
