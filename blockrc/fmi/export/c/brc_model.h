/* brc_model.h -- what the model-specific (generated) part of a blockrc FMU provides.
 *
 * A blockrc FMU is shared, hand-written C (this folder: the scheduler, the ODE
 * solvers, the FMI 2 / FMI 3 functions) on top of two generated files:
 *   model_equations.c  CasADi's C code of the diagram's fused functions;
 *   model.c            the tables below (sizes, start values, clock, delays,
 *                      variables) and the one `brc_model` object.
 *
 * Every model function has CasADi's calling convention
 *   int f(const double **arg, double **res, long long *iw, double *w, int mem)
 * with dense arguments and dense results.
 */
#ifndef BRC_MODEL_H
#define BRC_MODEL_H

typedef int (*brc_eval_fn)(const double **arg, double **res, long long *iw, double *w, int mem);
typedef int (*brc_work_fn)(long long *sz_arg, long long *sz_res, long long *sz_iw, long long *sz_w);

/* One generated CasADi function. */
typedef struct {
    brc_eval_fn eval;
    brc_work_fn work;
} BrcFunction;

/* One delayed read u(t - delay) of a signal. */
typedef struct {
    double delay;              /* [s] */
    int width;                 /* width of the delayed signal */
    int signal_offset;         /* where the delayed signal sits in the signal vector */
    int hist_offset;           /* where its piece [a, b, coefficients] sits in `hist` */
    int n_initial;             /* pieces of the initial history (before the start) */
    const double *initial;     /* n_initial rows of 2 + width * nodes values */
} BrcDelay;

/* What a value reference points at. */
typedef enum {
    BRC_VAR_TIME = 0,          /* the independent variable (FMI 3) */
    BRC_VAR_INPUT = 1,         /* ext[index] */
    BRC_VAR_OUTPUT = 2,        /* signals[index] */
    BRC_VAR_PARAMETER = 3,     /* p[index] */
    BRC_VAR_STATE = 4,         /* xc[index] */
    BRC_VAR_DERIVATIVE = 5     /* xdot[index] */
} BrcVarKind;

typedef struct {
    BrcVarKind kind;
    int index;
} BrcVariable;

typedef struct {
    const char *identifier;    /* model identifier */
    const char *token;         /* instantiation token / GUID */
    int n_xc, n_xd, n_held, n_hist, n_p, n_ext, n_sig;
    const double *xc0, *xd0, *held0, *p0, *ext0;

    /* signals(t, xc, held, hist, p, ext) -> all signals; ode(...) -> xdot */
    BrcFunction signals, ode;
    /* output_rates(t, xc, held, hist, p, ext, ext_rate) -> d/dt of all signals
       (may be NULL: no output derivatives) */
    const BrcFunction *signal_rates;

    /* Integer-tick clock: instant of tick n is (n * tick_num) / tick_den [s]. */
    int n_rates;
    long long tick_num, tick_den;
    const long long *period_ticks, *offset_ticks;
    /* event(t, xc, xd, held, hist, p, ext) -> (signals, xd_next, held_next), one per
       set of rates that hit together; event_masks[k] is the bit set of rates. */
    int n_events;
    const unsigned long long *event_masks;
    const BrcFunction *events;

    /* Delayed reads and their Chebyshev-Lobatto history. */
    int n_delays;
    const BrcDelay *delays;
    int nodes;                 /* K nodes per interval */
    const double *unit_nodes;  /* K nodes on [0, 1] */
    const double *fit_matrix;  /* K x K, row-major: values at nodes -> coefficients */
    double max_interval;       /* longest integration interval [s] */
    /* 1 if no event reads an input: co-simulation then processes the events at a
       communication point at the end of the step that reaches it; 0: at the start
       of the next step, after the importer has set the inputs at that instant. */
    int eager_events;

    /* Embedded solver defaults (co-simulation). */
    int solver;                /* 0: Dormand-Prince 5(4) adaptive, 1: fixed-step RK4 */
    double rtol, atol, fixed_step;

    int n_vars;
    const BrcVariable *vars;   /* indexed by value reference */
} BrcModel;

extern const BrcModel brc_model;

#endif
