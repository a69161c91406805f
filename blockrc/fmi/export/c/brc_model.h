/* brc_model.h -- what the model-specific (generated) part of a blockrc FMU provides.
 *
 * A blockrc FMU is shared, hand-written C (this folder: the scheduler, the ODE
 * solvers, the variable access, the FMI 2 / FMI 3 functions) on top of two
 * generated files:
 *   model_equations.c  CasADi's C code of the diagram's fused functions;
 *   model.c            the tables below (sizes, start values, clock, delays,
 *                      variables) and the one `brc_model` object.
 * All of it is compiled as the one translation unit fmu.c, where everything but
 * the FMI functions is static (see docs/fmi-export.md, "Symbols").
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
    BRC_VAR_DERIVATIVE = 5,    /* xdot[index] */
    BRC_VAR_INDICATOR = 6      /* event indicator (guard element) index */
} BrcVarKind;

/* One FMI variable: a scalar (FMI 2) or an array (FMI 3, row-major elements). */
typedef struct {
    const char *name;          /* FMI name, for messages */
    BrcVarKind kind;
    int count;                 /* number of scalar values */
    const int *index;          /* their positions in the vector of the kind */
    double min, max;           /* bounds the setters check (-DBL_MAX / DBL_MAX: none) */
} BrcVariable;

/* The interfaces the model description declares (bit set). */
#define BRC_MODEL_EXCHANGE 1
#define BRC_CO_SIMULATION 2

typedef struct {
    const char *identifier;    /* model identifier */
    const char *token;         /* instantiation token / GUID */
    int interfaces;            /* BRC_MODEL_EXCHANGE | BRC_CO_SIMULATION */
    int n_xc, n_xd, n_held, n_hist, n_p, n_ext, n_sig;
    const double *xc0, *xd0, *held0, *p0, *ext0;
    const double *xc_nominal;  /* nominal of each continuous state (model exchange) */

    /* f(t, xc, xd, held, hist, p, ext): signals -> all signals; ode -> xdot */
    BrcFunction signals, ode;
    /* signal_rates(t, xc, xd, held, hist, p, ext, ext_rate) -> d/dt of all signals
       (NULL: exported without output derivatives) */
    const BrcFunction *signal_rates;
    /* directional(t, xc, xd, held, hist, p, ext, dxc, dext) -> (dsignals, dxdot);
       adjoint(t, xc, xd, held, hist, p, ext, bsignals, bxdot) -> (bxc, bext) */
    BrcFunction directional, adjoint;

    /* State events (witness functions of blocks, docs/semantics.md E1-E8): one event
       indicator per guard element, in the order of blockrc's layout.
       indicators(t, xc, xd, held, hist, p, ext) -> z: the guard values;
       witness(t, xc, xd, held, hist, p, ext) -> (z, z_rate): with their rates along
       the flow (signs after an event, E7). NULL when n_indicators = 0. */
    int n_indicators;
    const BrcFunction *indicators, *witness;
    const signed char *watch;      /* per element: 1 rising, -1 falling, 0 both */
    const char *const *indicator_names;  /* per element: "block/path:witness" */
    /* Time events (E9): next_time(t, xc, xd, held, hist, p, ext) -> the instant each
       announces (inf: none). NULL when n_time_events = 0. */
    int n_time_events;
    const BrcFunction *next_time;
    const char *const *time_event_names;
    /* action(t, xc, xd, held, hist, p, ext, fired, timed) -> (xc_next, xd_next): the
       resets and updates of the fired guard elements and due time events (0/1 each,
       E3). NULL when the model has neither. */
    const BrcFunction *action;

    /* The scheduler's constants, written from blockrc's Python sources at export. */
    double time_tol;           /* relative: instants closer than this are one instant */
    double event_tol;          /* width of a located crossing's bracket [s], scaled by max(1, |t|) */
    int max_locate_iterations; /* regula falsi steps that narrow a bracket (co-simulation) */
    int max_event_iterations;  /* rounds at one instant before an error (E5) */
    double zeno_gap;           /* [s] state events closer than this count as accumulating (E6) */
    int zeno_events;           /* that many in a row stop the run (E6) */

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

#endif
