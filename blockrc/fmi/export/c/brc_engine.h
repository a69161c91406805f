/* brc_engine.h -- the run-time of a blockrc FMU, independent of the FMI version.
 *
 * The engine replays blockrc's hybrid scheduler (blockrc/simulation/simulator.py)
 * in C: sample instants are exact integer ticks; at a tick the periodic blocks of
 * the rates that hit are evaluated and updated in one generated event function;
 * between ticks the continuous state is integrated over intervals that also end
 * at the breakpoints of delayed reads (recorded interval ends plus the delay), and
 * every interval's delayed signals are kept as Chebyshev-Lobatto pieces, exactly
 * as blockrc keeps them.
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

typedef struct {
    const BrcModel *m;
    double t;                  /* current time [s] */
    double *xc, *xd, *held, *p, *ext;
    double *ext_rate;          /* d/dt of the inputs (FMI 2 input derivatives), else 0 */
    double ext_time;           /* time at which `ext` holds */
    double *ext_now, *sig, *xdot, *hist;
    int has_tick;
    long long next_tick;
    int n_breaks, cap_breaks;
    double *breaks;            /* future interval ends, ascending */
    BrcTrack *tracks;          /* one per delayed read */
    int started;
    int solver;                /* 0: Dormand-Prince 5(4), 1: RK4 */
    double rtol, atol, fixed_step, h_next;
    long long n_steps, n_rejected, n_events;
    /* work space (not part of the FMU state) */
    const double **arg;
    double **res;
    long long *iw;
    double *w;
    double *k[7], *ytmp, *yerr, *y1, *node_x, *node_sig, *ev_sig, *ev_xd, *ev_held;
    char message[512];
} BrcEngine;

BrcEngine *brc_new(const BrcModel *m);
void brc_free(BrcEngine *e);
void brc_reset(BrcEngine *e);

/* Initialise the clock, the held outputs and the delay history at time t0. */
int brc_start(BrcEngine *e, double t0);

/* Process every event at or before the current time, then integrate to `stop`
   (events at `stop` itself are left for the next call). */
int brc_advance(BrcEngine *e, double stop);

/* The instant of the next sample tick, if any (returns 0 if none). */
int brc_next_event_time(const BrcEngine *e, double *time);

/* A stop time within rounding of the next sample instant is moved onto it. */
double brc_snap_to_tick(const BrcEngine *e, double stop);

/* Process the events due at the current time (model exchange). */
int brc_process_due_events(BrcEngine *e);

/* All signals / the state derivative at (t, xc) into e->sig / e->xdot. */
int brc_signals(BrcEngine *e);
int brc_derivatives(BrcEngine *e);
/* d/dt of all signals (needs m->signal_rates) into `rates`. */
int brc_signal_rates(BrcEngine *e, double *rates);

/* Set input `index` at the current time; its rate is reset to 0. */
void brc_set_input(BrcEngine *e, int index, double value);
void brc_set_input_rate(BrcEngine *e, int index, double rate);

/* FMU state: a deep copy of everything that changes during a run. */
BrcEngine *brc_clone(const BrcEngine *e);
int brc_copy_state(BrcEngine *dst, const BrcEngine *src);
size_t brc_serialized_size(const BrcEngine *e);
void brc_serialize(const BrcEngine *e, double *out);
int brc_deserialize(BrcEngine *e, const double *in, size_t n);

#endif
