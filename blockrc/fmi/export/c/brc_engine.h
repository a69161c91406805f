/* brc_engine.h -- the run-time of a blockrc FMU, independent of the FMI version.
 *
 * The engine replays blockrc's hybrid scheduler (blockrc/simulation/simulator.py)
 * in C: sample instants are exact integer ticks; at a tick the periodic blocks of
 * the rates that hit are evaluated and updated in one generated event function;
 * state events (zero crossings of the blocks' witnesses) and time events follow
 * rules E1-E9 of docs/semantics.md, with the generated witness, action and
 * next-time functions;
 * between ticks the continuous state is integrated over intervals that also end
 * at the breakpoints of delayed reads (recorded interval ends plus the delay), and
 * every interval's delayed signals are kept as Chebyshev-Lobatto pieces, exactly
 * as blockrc keeps them.
 *
 * Everything declared here is static: the FMU is one translation unit (fmu.c).
 */
#ifndef BRC_ENGINE_H
#define BRC_ENGINE_H

#include <stddef.h>
#include "brc_model.h"

/* The recorded past of one delayed read: pieces [a, b, coefficients], oldest first. */
typedef struct {
    int count, capacity, row;  /* row = 2 + width * nodes doubles per piece */
    double *data;
} BrcTrack;

/* Where the interface is in its life cycle; part of the FMU state, so that a state
   restored into a fresh instance continues from where it was saved. */
typedef enum {
    BRC_PHASE_INSTANTIATED = 0,
    BRC_PHASE_INITIALIZATION = 1,
    BRC_PHASE_RUNNING = 2,     /* event / continuous-time mode (ME), step mode (CS) */
    BRC_PHASE_TERMINATED = 3,
    BRC_PHASE_ERROR = 4
} BrcPhase;

typedef struct {
    const BrcModel *m;
    double t;                  /* current time [s] */
    double *xc, *xd, *held, *p, *ext;
    double *ext_rate;          /* d/dt of the inputs (FMI 2 input derivatives), else 0 */
    double ext_time;           /* time at which `ext` holds */
    double *ext_now, *sig, *xdot, *hist;
    int has_tick;
    long long next_tick;
    /* state and time events */
    double *signs;             /* last nonzero sign of each guard element (0: none yet) */
    double *next_times;        /* the instant each time event announced */
    int announced;             /* the time events were asked once (at the first instant) */
    int has_pending;           /* co-simulation: a located crossing waits at e->t */
    double *pending;           /* its guard elements (0/1) */
    int settled;               /* time and states are those the last instant left (E7: seen) */
    double last_state_event;   /* instant of the last state event (Zeno check) */
    long long short_gaps;      /* consecutive state events closer than zeno_gap */
    int n_breaks, cap_breaks;
    double *breaks;            /* future interval ends, ascending */
    BrcTrack *tracks;          /* one per delayed read */
    int started;
    int phase;                 /* BrcPhase */
    double start_time;         /* of the run (fmiSetupExperiment / fmi3EnterInitializationMode) */
    int solver;                /* 0: Dormand-Prince 5(4), 1: RK4 */
    double rtol, atol, fixed_step, h_next;
    long long n_steps, n_rejected, n_events;
    /* caches and work space (not part of the FMU state) */
    int signals_valid;         /* e->sig holds the signals at (t, xc, inputs) */
    const double **arg;
    double **res;
    long long *iw;
    double *w;
    double *k[7], *ytmp, *yerr, *y1, *node_x, *node_sig, *ev_sig, *ev_xd, *ev_held, *ev_xc, *ev_xdot;
    double *seed_xc, *seed_ext, *sens_sig, *sens_xdot;
    /* event work space: guard values and rates, fired / due masks, announced times; for
       locating a crossing (co-simulation) the state at the interval start, a trial state,
       the working signs and the guard values at the bracket ends and the trial */
    double *ev_g, *ev_rate, *ev_fired, *ev_timed, *ev_zero, *ev_times;
    double *loc_xa, *loc_x, *loc_s, *loc_g, *loc_flo, *loc_fhi, *loc_ghi;
    char message[512];
} BrcEngine;

/* What one event iteration reports (fmi2EventInfo / fmi3UpdateDiscreteStates). */
typedef struct {
    int discrete_states_need_update;
    int terminate;
    int nominals_changed;
    int values_changed;        /* states changed or the state derivative jumped */
    int next_time_defined;
    double next_time;
    long long ticks;           /* sample ticks processed by this iteration */
    long long state_events;    /* guard crossings that fired (E1, E4) */
    long long time_events;     /* time events that fired (E2) */
    const char *zeno;          /* set when state events accumulate (E6): the witness */
} BrcEventInfo;

static BrcEngine *brc_new(const BrcModel *m);
static void brc_free(BrcEngine *e);
static void brc_reset(BrcEngine *e);

/* Initialise the clock, the held outputs and the delay history at e->start_time. */
static int brc_start(BrcEngine *e);

/* Process every event at or before the current time, then integrate to `stop`
   (events at `stop` itself are left for the next call). */
static int brc_advance(BrcEngine *e, double stop);

/* The next event instant (sample tick or announced time event), if any (returns 0 if none). */
static int brc_next_event_time(const BrcEngine *e, double *time);

/* A stop time within rounding of the next event instant is moved onto it. */
static double brc_snap_to_tick(const BrcEngine *e, double stop);

/* Process the events due at the current time (co-simulation): the instant below, with
   the crossing the embedded solver located; Zeno behaviour is an error here. */
static int brc_process_due_events(BrcEngine *e);

/* Model exchange event mode: everything that happens at the current instant, by
   blockrc's rules (docs/semantics.md E1-E9): the crossing the importer located, the
   time events due, the sample tick, then event iteration until no guard element
   crosses; `info` says what changed and when the next event is. */
static int brc_event_update(BrcEngine *e, BrcEventInfo *info);

/* Whether an event instant lies before the current time (the importer stepped over it). */
static int brc_missed_event(const BrcEngine *e, double *event_time);

/* After an accepted step of the importer's integrator: the signs of the guard elements
   that did not cross move on; returns 1 if some element crossed (an event is due). */
static int brc_completed_step(BrcEngine *e);

/* Event indicators at the current time into z[0..n) (n must be m->n_indicators). */
static int brc_event_indicators(BrcEngine *e, double *z, size_t n);

/* All signals / the state derivative at (t, xc) into e->sig / e->xdot. */
static int brc_signals(BrcEngine *e);
static int brc_derivatives(BrcEngine *e);
/* d/dt of all signals (needs m->signal_rates) into `rates`. */
static int brc_signal_rates(BrcEngine *e, double *rates);
/* Directional derivative of (signals, xdot) along (e->seed_xc, e->seed_ext) into
   (e->sens_sig, e->sens_xdot); adjoint: seeds on (sens_sig, sens_xdot), result in
   (seed_xc, seed_ext). */
static int brc_directional(BrcEngine *e);
static int brc_adjoint(BrcEngine *e);

/* Set input `index` at the current time; its rate is reset to 0. */
static void brc_set_input(BrcEngine *e, int index, double value);
static void brc_set_input_rate(BrcEngine *e, int index, double rate);
static void brc_set_time(BrcEngine *e, double t);
static void brc_set_states(BrcEngine *e, const double *x);

/* FMU state: a deep copy of everything that changes during a run. */
static BrcEngine *brc_clone(const BrcEngine *e);
static int brc_copy_state(BrcEngine *dst, const BrcEngine *src);
static size_t brc_serialized_size(const BrcEngine *e);
static void brc_serialize(const BrcEngine *e, double *out);
static int brc_deserialize(BrcEngine *e, const double *in, size_t n);

#endif
