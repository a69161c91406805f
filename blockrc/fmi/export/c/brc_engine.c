/* brc_engine.c -- blockrc's hybrid scheduler in C (see brc_engine.h).
 * Compiled only as part of fmu.c (on its own this file is empty). */
#ifdef BRC_UNITY_BUILD
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "brc_engine.h"
#include "brc_solver.h"

static int fail(BrcEngine *e, const char *what, double t) {
    snprintf(e->message, sizeof(e->message), "%s (t = %.17g s)", what, t);
    return -1;
}

/* ------------------------------------------------------------------ clock */
static double to_time(const BrcModel *m, long long ticks) {
    return (double)(ticks * m->tick_num) / (double)m->tick_den;
}

static long long next_hit(const BrcModel *m, int r, long long ticks) {
    long long p = m->period_ticks[r], o = m->offset_ticks[r];
    if (ticks <= o) return o;
    long long k = (ticks - o + p - 1) / p;
    return o + k * p;
}

static int hits(const BrcModel *m, int r, long long ticks) {
    long long p = m->period_ticks[r], o = m->offset_ticks[r];
    return ticks >= o && (ticks - o) % p == 0;
}

static long long ticks_at_or_after(const BrcModel *m, double t) {
    long long n = (long long)floor(t * (double)m->tick_den / (double)m->tick_num);
    if (n < 0) n = 0;
    while (to_time(m, n) < t) n++;
    while (n > 0 && to_time(m, n - 1) >= t) n--;
    return n;
}

/* Instants closer than this (relative, m->time_tol) are one instant. */
static double time_tol(const BrcEngine *e, double t) { return e->m->time_tol * fmax(1.0, fabs(t)); }

static int brc_next_event_time(const BrcEngine *e, double *time) {
    int defined = 0;
    double best = INFINITY;
    if (e->has_tick) {
        best = to_time(e->m, e->next_tick);
        defined = 1;
    }
    for (int i = 0; i < e->m->n_time_events; i++)
        if (e->next_times[i] < best) {
            best = e->next_times[i];
            defined = 1;
        }
    if (defined) *time = best;
    return defined;
}

static double brc_snap_to_tick(const BrcEngine *e, double stop) {
    double tk;
    if (brc_next_event_time(e, &tk) && fabs(tk - stop) <= time_tol(e, stop)) return tk;
    return stop;
}

/* ------------------------------------------------------------------ calls */
static void fill_history(BrcEngine *e, double ta, double tb);

static void ext_at(BrcEngine *e, double t) {
    for (int i = 0; i < e->m->n_ext; i++) e->ext_now[i] = e->ext[i] + (t - e->ext_time) * e->ext_rate[i];
}

static int call(BrcEngine *e, const BrcFunction *fn, const double **arg, double **res) {
    for (int i = 0; arg[i] != (const double *)-1; i++) e->arg[i] = arg[i];
    for (int i = 0; res[i] != (double *)-1; i++) e->res[i] = res[i];
    return fn->eval(e->arg, e->res, e->iw, e->w, 0);
}

#define END_ARGS ((const double *)-1)
#define END_RES ((double *)-1)

static int eval_signals(BrcEngine *e, double t, const double *xc, double *sig) {
    ext_at(e, t);
    const double *arg[] = {&t, xc, e->xd, e->held, e->hist, e->p, e->ext_now, END_ARGS};
    double *res[] = {sig, END_RES};
    return call(e, &e->m->signals, arg, res);
}

static int rhs(void *ctx, double t, const double *x, double *xdot) {
    BrcEngine *e = (BrcEngine *)ctx;
    ext_at(e, t);
    const double *arg[] = {&t, x, e->xd, e->held, e->hist, e->p, e->ext_now, END_ARGS};
    double *res[] = {xdot, END_RES};
    if (call(e, &e->m->ode, arg, res)) return -1;
    for (int i = 0; i < e->m->n_xc; i++)
        if (!isfinite(xdot[i])) return -1;
    return 0;
}

static int brc_signals(BrcEngine *e) {
    if (e->signals_valid) return 0;
    fill_history(e, e->t, e->t);
    if (eval_signals(e, e->t, e->xc, e->sig)) return fail(e, "the signals could not be evaluated", e->t);
    e->signals_valid = 1;
    return 0;
}

static int brc_derivatives(BrcEngine *e) {
    if (rhs(e, e->t, e->xc, e->xdot)) return fail(e, "the state derivative is not finite", e->t);
    return 0;
}

static int brc_signal_rates(BrcEngine *e, double *rates) {
    const BrcModel *m = e->m;
    if (!m->signal_rates) return fail(e, "this FMU was exported without output derivatives", e->t);
    double t = e->t;
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, e->ext_rate, END_ARGS};
    double *res[] = {rates, END_RES};
    if (call(e, m->signal_rates, arg, res)) return fail(e, "the output derivatives could not be evaluated", t);
    return 0;
}

/* Jacobian-vector product of the continuous part at the current time. */
static int brc_directional(BrcEngine *e) {
    const BrcModel *m = e->m;
    double t = e->t;
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, e->seed_xc, e->seed_ext, END_ARGS};
    double *res[] = {e->sens_sig, e->sens_xdot, END_RES};
    if (call(e, &m->directional, arg, res)) return fail(e, "the directional derivative could not be evaluated", t);
    return 0;
}

/* Vector-Jacobian product: seeds on (sens_sig, sens_xdot), result into (seed_xc, seed_ext). */
static int brc_adjoint(BrcEngine *e) {
    const BrcModel *m = e->m;
    double t = e->t;
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, e->sens_sig, e->sens_xdot, END_ARGS};
    double *res[] = {e->seed_xc, e->seed_ext, END_RES};
    if (call(e, &m->adjoint, arg, res)) return fail(e, "the adjoint derivative could not be evaluated", t);
    return 0;
}

static int brc_event_indicators(BrcEngine *e, double *z, size_t n) {
    const BrcModel *m = e->m;
    if (n != (size_t)m->n_indicators) return fail(e, "wrong number of event indicators requested", e->t);
    if (n == 0) return 0;
    double t = e->t;
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, END_ARGS};
    double *res[] = {z, END_RES};
    if (call(e, m->indicators, arg, res)) return fail(e, "the event indicators could not be evaluated", t);
    return 0;
}

static void brc_set_time(BrcEngine *e, double t) {
    if (t != e->t) e->settled = 0;
    e->t = t;
    e->signals_valid = 0;
}

static void brc_set_states(BrcEngine *e, const double *x) {
    if (memcmp(e->xc, x, sizeof(double) * e->m->n_xc) != 0) e->settled = 0;
    memcpy(e->xc, x, sizeof(double) * e->m->n_xc);
    e->signals_valid = 0;
}

static void brc_set_input(BrcEngine *e, int index, double value) {
    /* keep the other inputs' extrapolation anchored at the current time */
    ext_at(e, e->t);
    memcpy(e->ext, e->ext_now, sizeof(double) * e->m->n_ext);
    e->ext_time = e->t;
    e->ext[index] = value;
    e->ext_rate[index] = 0.0;
    e->signals_valid = 0;
}

static void brc_set_input_rate(BrcEngine *e, int index, double rate) {
    ext_at(e, e->t);
    memcpy(e->ext, e->ext_now, sizeof(double) * e->m->n_ext);
    e->ext_time = e->t;
    e->ext_rate[index] = rate;
    e->signals_valid = 0;
}

/* ------------------------------------------------------------------ history */
static int track_push(BrcTrack *tr, const double *piece) {
    if (tr->count == tr->capacity) {
        int cap = tr->capacity ? 2 * tr->capacity : 16;
        double *d = (double *)realloc(tr->data, sizeof(double) * (size_t)cap * tr->row);
        if (!d) return -1;
        tr->data = d;
        tr->capacity = cap;
    }
    memcpy(tr->data + (size_t)tr->count * tr->row, piece, sizeof(double) * tr->row);
    tr->count++;
    return 0;
}

/* The piece containing t: the last one starting at or before it (else the first). */
static const double *track_piece_at(const BrcTrack *tr, double t) {
    int lo = 0, hi = tr->count; /* first index with start > t */
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (tr->data[(size_t)mid * tr->row] <= t) lo = mid + 1;
        else hi = mid;
    }
    int i = lo - 1;
    if (i < 0) i = 0;
    return tr->data + (size_t)i * tr->row;
}

static void track_forget_before(BrcTrack *tr, double t) {
    int keep = 0;
    while (keep < tr->count - 1 && tr->data[(size_t)keep * tr->row + 1] < t) keep++;
    if (keep) {
        memmove(tr->data, tr->data + (size_t)keep * tr->row, sizeof(double) * (size_t)(tr->count - keep) * tr->row);
        tr->count -= keep;
    }
}

static int add_break(BrcEngine *e, double t) {
    if (e->n_breaks == e->cap_breaks) {
        int cap = e->cap_breaks ? 2 * e->cap_breaks : 16;
        double *b = (double *)realloc(e->breaks, sizeof(double) * cap);
        if (!b) return -1;
        e->breaks = b;
        e->cap_breaks = cap;
    }
    int i = e->n_breaks;
    while (i > 0 && e->breaks[i - 1] > t) {
        e->breaks[i] = e->breaks[i - 1];
        i--;
    }
    e->breaks[i] = t;
    e->n_breaks++;
    return 0;
}

static void pop_breaks_until(BrcEngine *e, double t) {
    int k = 0;
    while (k < e->n_breaks && e->breaks[k] <= t) k++;
    if (k) {
        memmove(e->breaks, e->breaks + k, sizeof(double) * (e->n_breaks - k));
        e->n_breaks -= k;
    }
}

/* hist <- for each delayed read, the piece at mid(ta, tb) - delay. */
static void fill_history(BrcEngine *e, double ta, double tb) {
    const BrcModel *m = e->m;
    for (int d = 0; d < m->n_delays; d++) {
        const BrcDelay *dl = &m->delays[d];
        const double *piece = track_piece_at(&e->tracks[d], 0.5 * (ta + tb) - dl->delay);
        memcpy(e->hist + dl->hist_offset, piece, sizeof(double) * e->tracks[d].row);
    }
}

/* ------------------------------------------------------------------ life cycle */
static long long max_ll(long long a, long long b) { return a > b ? a : b; }

static BrcEngine *brc_new(const BrcModel *m) {
    BrcEngine *e = (BrcEngine *)calloc(1, sizeof(BrcEngine));
    if (!e) return NULL;
    e->m = m;
    size_t nx = (size_t)(m->n_xc > 0 ? m->n_xc : 1);
    size_t K = (size_t)(m->nodes > 0 ? m->nodes : 1);
    e->xc = calloc(nx, sizeof(double));
    e->xd = calloc(m->n_xd + 1, sizeof(double));
    e->held = calloc(m->n_held + 1, sizeof(double));
    e->p = calloc(m->n_p + 1, sizeof(double));
    e->ext = calloc(m->n_ext + 1, sizeof(double));
    e->ext_rate = calloc(m->n_ext + 1, sizeof(double));
    e->ext_now = calloc(m->n_ext + 1, sizeof(double));
    e->sig = calloc(m->n_sig + 1, sizeof(double));
    e->xdot = calloc(nx, sizeof(double));
    e->hist = calloc(m->n_hist + 1, sizeof(double));
    e->tracks = calloc(m->n_delays + 1, sizeof(BrcTrack));
    for (int i = 0; i < 7; i++) e->k[i] = calloc(nx, sizeof(double));
    e->ytmp = calloc(nx, sizeof(double));
    e->yerr = calloc(nx, sizeof(double));
    e->y1 = calloc(nx, sizeof(double));
    e->node_x = calloc(K * nx, sizeof(double));
    e->node_sig = calloc(K * (m->n_sig + 1), sizeof(double));
    e->ev_sig = calloc(m->n_sig + 1, sizeof(double));
    e->ev_xd = calloc(m->n_xd + 1, sizeof(double));
    e->ev_held = calloc(m->n_held + 1, sizeof(double));
    e->ev_xc = calloc(nx, sizeof(double));
    e->ev_xdot = calloc(nx, sizeof(double));
    e->seed_xc = calloc(nx, sizeof(double));
    e->seed_ext = calloc(m->n_ext + 1, sizeof(double));
    e->sens_sig = calloc(m->n_sig + 1, sizeof(double));
    e->sens_xdot = calloc(nx, sizeof(double));
    size_t ni = (size_t)m->n_indicators + 1, nt = (size_t)m->n_time_events + 1;
    e->signs = calloc(ni, sizeof(double));
    e->pending = calloc(ni, sizeof(double));
    e->next_times = calloc(nt, sizeof(double));
    e->ev_g = calloc(ni, sizeof(double));
    e->ev_rate = calloc(ni, sizeof(double));
    e->ev_fired = calloc(ni, sizeof(double));
    e->ev_timed = calloc(nt, sizeof(double));
    e->ev_zero = calloc(ni + nt, sizeof(double));
    e->ev_times = calloc(nt, sizeof(double));
    e->loc_xa = calloc(nx, sizeof(double));
    e->loc_x = calloc(nx, sizeof(double));
    e->loc_s = calloc(ni, sizeof(double));
    e->loc_g = calloc(ni, sizeof(double));
    e->loc_flo = calloc(ni, sizeof(double));
    e->loc_fhi = calloc(ni, sizeof(double));
    e->loc_ghi = calloc(ni, sizeof(double));
    long long sz_arg = 0, sz_res = 0, sz_iw = 0, sz_w = 0;
    const BrcFunction *fns[9] = {&m->signals, &m->ode, m->signal_rates, &m->directional, &m->adjoint,
                                 m->indicators, m->witness, m->next_time, m->action};
    for (int i = 0; i < 9 + m->n_events; i++) {
        const BrcFunction *f = i < 9 ? fns[i] : &m->events[i - 9];
        if (!f || !f->work) continue;
        long long a, r, iw, w;
        f->work(&a, &r, &iw, &w);
        sz_arg = max_ll(sz_arg, a);
        sz_res = max_ll(sz_res, r);
        sz_iw = max_ll(sz_iw, iw);
        sz_w = max_ll(sz_w, w);
    }
    e->arg = calloc(sz_arg + 12, sizeof(double *));
    e->res = calloc(sz_res + 4, sizeof(double *));
    e->iw = calloc(sz_iw + 1, sizeof(long long));
    e->w = calloc(sz_w + 1, sizeof(double));
    if (!e->xc || !e->xd || !e->held || !e->p || !e->ext || !e->ext_rate || !e->ext_now || !e->sig ||
        !e->xdot || !e->hist || !e->tracks || !e->ytmp || !e->yerr || !e->y1 || !e->node_x || !e->node_sig ||
        !e->ev_sig || !e->ev_xd || !e->ev_held || !e->ev_xc || !e->ev_xdot || !e->seed_xc || !e->seed_ext ||
        !e->sens_sig || !e->sens_xdot || !e->arg || !e->res || !e->iw || !e->w || !e->signs || !e->pending ||
        !e->next_times || !e->ev_g || !e->ev_rate || !e->ev_fired || !e->ev_timed || !e->ev_zero ||
        !e->ev_times || !e->loc_xa || !e->loc_x || !e->loc_s || !e->loc_g || !e->loc_flo || !e->loc_fhi ||
        !e->loc_ghi) {
        brc_free(e);
        return NULL;
    }
    for (int i = 0; i < 7; i++)
        if (!e->k[i]) {
            brc_free(e);
            return NULL;
        }
    for (int d = 0; d < m->n_delays; d++) e->tracks[d].row = 2 + m->delays[d].width * m->nodes;
    brc_reset(e);
    return e;
}

static void brc_free(BrcEngine *e) {
    if (!e) return;
    if (e->tracks)
        for (int d = 0; d < e->m->n_delays; d++) free(e->tracks[d].data);
    free(e->tracks);
    free(e->breaks);
    double *bufs[] = {e->xc, e->xd, e->held, e->p, e->ext, e->ext_rate, e->ext_now, e->sig, e->xdot, e->hist,
                      e->ytmp, e->yerr, e->y1, e->node_x, e->node_sig, e->ev_sig, e->ev_xd, e->ev_held, e->ev_xc,
                      e->ev_xdot, e->seed_xc, e->seed_ext, e->sens_sig, e->sens_xdot, e->w, e->signs,
                      e->pending, e->next_times, e->ev_g, e->ev_rate, e->ev_fired, e->ev_timed, e->ev_zero,
                      e->ev_times, e->loc_xa, e->loc_x, e->loc_s, e->loc_g, e->loc_flo, e->loc_fhi, e->loc_ghi};
    for (size_t i = 0; i < sizeof(bufs) / sizeof(bufs[0]); i++) free(bufs[i]);
    for (int i = 0; i < 7; i++) free(e->k[i]);
    free((void *)e->arg);
    free(e->res);
    free(e->iw);
    free(e);
}

/* No sign seen yet, nothing announced, no crossing pending (a run's start). */
static void reset_events(BrcEngine *e) {
    const BrcModel *m = e->m;
    memset(e->signs, 0, sizeof(double) * (m->n_indicators + 1));
    memset(e->pending, 0, sizeof(double) * (m->n_indicators + 1));
    for (int i = 0; i < m->n_time_events; i++) e->next_times[i] = INFINITY;
    e->announced = 0;
    e->has_pending = 0;
    e->settled = 0;
    e->last_state_event = -INFINITY;
    e->short_gaps = 0;
}

static void brc_reset(BrcEngine *e) {
    const BrcModel *m = e->m;
    e->t = 0.0;
    memcpy(e->xc, m->xc0, sizeof(double) * m->n_xc);
    memcpy(e->xd, m->xd0, sizeof(double) * m->n_xd);
    memcpy(e->held, m->held0, sizeof(double) * m->n_held);
    memcpy(e->p, m->p0, sizeof(double) * m->n_p);
    memcpy(e->ext, m->ext0, sizeof(double) * m->n_ext);
    memset(e->ext_rate, 0, sizeof(double) * (m->n_ext + 1));
    e->ext_time = 0.0;
    memset(e->hist, 0, sizeof(double) * (m->n_hist + 1));
    for (int d = 0; d < m->n_delays; d++) e->tracks[d].count = 0;
    e->n_breaks = 0;
    e->has_tick = 0;
    e->next_tick = 0;
    reset_events(e);
    e->started = 0;
    e->phase = BRC_PHASE_INSTANTIATED;
    e->start_time = 0.0;
    e->solver = m->solver;
    e->rtol = m->rtol;
    e->atol = m->atol;
    e->fixed_step = m->fixed_step;
    e->h_next = 0.0;
    e->n_steps = e->n_rejected = e->n_events = 0;
    e->signals_valid = 0;
    e->message[0] = 0;
}

static int brc_start(BrcEngine *e) {
    const BrcModel *m = e->m;
    double t0 = e->start_time;
    e->t = t0;
    e->ext_time = t0;
    e->signals_valid = 0;
    if (m->n_delays > 0 && t0 != 0.0)
        return fail(e, "this FMU has delayed reads, whose initial history was exported for start time 0", t0);
    e->has_tick = m->n_rates > 0;
    if (e->has_tick) e->next_tick = ticks_at_or_after(m, t0);
    reset_events(e);
    e->n_breaks = 0;
    for (int d = 0; d < m->n_delays; d++) {
        const BrcDelay *dl = &m->delays[d];
        BrcTrack *tr = &e->tracks[d];
        tr->count = 0;
        for (int j = 0; j < dl->n_initial; j++) {
            const double *piece = dl->initial + (size_t)j * tr->row;
            if (track_push(tr, piece) || add_break(e, piece[1] + dl->delay)) return fail(e, "out of memory", t0);
        }
    }
    e->started = 1;
    return 0;
}

/* ------------------------------------------------------------------ events */
static int process_event(BrcEngine *e) {
    const BrcModel *m = e->m;
    long long tick = e->next_tick;
    double t = to_time(m, tick);
    unsigned long long mask = 0;
    for (int r = 0; r < m->n_rates; r++)
        if (hits(m, r, tick)) mask |= 1ULL << r;
    int k = 0;
    while (k < m->n_events && m->event_masks[k] != mask) k++;
    if (k == m->n_events) return fail(e, "no event function for this combination of rates", t);
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, END_ARGS};
    double *res[] = {e->ev_sig, e->ev_xd, e->ev_held, END_RES};
    if (call(e, &m->events[k], arg, res)) return fail(e, "the event function failed", t);
    for (int i = 0; i < m->n_xd; i++)
        if (!isfinite(e->ev_xd[i])) return fail(e, "a discrete state became NaN or infinite", t);
    for (int i = 0; i < m->n_held; i++)
        if (!isfinite(e->ev_held[i])) return fail(e, "a sampled output became NaN or infinite", t);
    memcpy(e->xd, e->ev_xd, sizeof(double) * m->n_xd);
    memcpy(e->held, e->ev_held, sizeof(double) * m->n_held);
    long long next = -1;
    for (int r = 0; r < m->n_rates; r++) {
        long long h = next_hit(m, r, tick + 1);
        if (next < 0 || h < next) next = h;
    }
    e->next_tick = next;
    e->n_events++;
    return 0;
}

/* ---- state and time events (docs/semantics.md, E1-E9) */

/* Whether guard element i crossed zero relative to its last nonzero sign `sign`, in a
   direction its witness watches (E1). */
static int crossed(const BrcModel *m, int i, double sign, double g) {
    return (m->watch[i] >= 0 && sign < 0 && g >= 0) || (m->watch[i] <= 0 && sign > 0 && g <= 0);
}

static double sign_of(double x) { return x > 0 ? 1.0 : -1.0; }

/* The guard values (and, if `rate`, their rates along the flow) at (t, xc), with the
   delay history as it stands in e->hist. */
static int eval_guards(BrcEngine *e, double t, const double *xc, double *g, double *rate) {
    ext_at(e, t);
    const double *arg[] = {&t, xc, e->xd, e->held, e->hist, e->p, e->ext_now, END_ARGS};
    double *res_g[] = {g, END_RES};
    double *res_rate[] = {g, rate, END_RES};
    if (call(e, rate ? e->m->witness : e->m->indicators, arg, rate ? res_rate : res_g))
        return fail(e, "the event indicators could not be evaluated", t);
    return 0;
}

/* The resets and updates of the fired guard elements and the due time events (E3). */
static int act(BrcEngine *e, const double *fired, const double *timed) {
    const BrcModel *m = e->m;
    double t = e->t;
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, fired, timed, END_ARGS};
    double *res[] = {e->loc_x, e->ev_xd, END_RES};
    if (call(e, m->action, arg, res)) return fail(e, "an event reset or update could not be evaluated", t);
    for (int i = 0; i < m->n_xc; i++)
        if (!isfinite(e->loc_x[i])) return fail(e, "an event reset or update is not finite", t);
    for (int i = 0; i < m->n_xd; i++)
        if (!isfinite(e->ev_xd[i])) return fail(e, "an event reset or update is not finite", t);
    memcpy(e->xc, e->loc_x, sizeof(double) * m->n_xc);
    memcpy(e->xd, e->ev_xd, sizeof(double) * m->n_xd);
    e->signals_valid = 0;
    return 0;
}

/* Ask every time event for its next instant; `fired` (or NULL): the ones that just
   fired, which must announce a later instant (E9). */
static int announce(BrcEngine *e, const double *fired) {
    const BrcModel *m = e->m;
    double t = e->t;
    fill_history(e, t, t);
    ext_at(e, t);
    const double *arg[] = {&t, e->xc, e->xd, e->held, e->hist, e->p, e->ext_now, END_ARGS};
    double *res[] = {e->ev_times, END_RES};
    if (call(e, m->next_time, arg, res)) return fail(e, "the next time events could not be evaluated", t);
    for (int i = 0; i < m->n_time_events; i++) {
        double v = e->ev_times[i];
        if (isnan(v) || (fired && fired[i] > 0 && v <= t)) {
            snprintf(e->message, sizeof(e->message), "the time event %s does not advance: it announces "
                     "%.17g s after firing at t = %.17g s (next_time must be later, or inf)",
                     m->time_event_names[i], v, t);
            return -1;
        }
    }
    memcpy(e->next_times, e->ev_times, sizeof(double) * m->n_time_events);
    return 0;
}

/* A state event at the current time: count it towards the Zeno bound (E6). */
static void count_state_event(BrcEngine *e, BrcEventInfo *info, const double *fired) {
    const BrcModel *m = e->m;
    if (e->t - e->last_state_event < m->zeno_gap) e->short_gaps++;
    else e->short_gaps = 0;
    e->last_state_event = e->t;
    if (e->short_gaps >= m->zeno_events && !info->zeno)
        for (int i = 0; i < m->n_indicators; i++)
            if (fired[i] > 0) {
                info->zeno = m->indicator_names[i];
                break;
            }
}

/* Event iteration (E4, E5, E7): fire the elements that crossed because of the jumps at
   this instant until none does; then every sign is that of its value (or rate). */
static int iterate(BrcEngine *e, BrcEventInfo *info, int *acted) {
    const BrcModel *m = e->m;
    int n = m->n_indicators;
    for (int round = 0; round < m->max_event_iterations; round++) {
        fill_history(e, e->t, e->t);
        if (eval_guards(e, e->t, e->xc, e->ev_g, e->ev_rate)) return -1;
        int any = 0;
        for (int i = 0; i < n; i++) {
            double g = e->ev_g[i];
            /* an element resting exactly on zero does not fire again */
            e->ev_fired[i] = crossed(m, i, e->signs[i], g) && g != 0 ? 1.0 : 0.0;
            any += e->ev_fired[i] > 0;
            if (g != 0) e->signs[i] = sign_of(g);
            else if (e->ev_rate[i] != 0) e->signs[i] = sign_of(e->ev_rate[i]);
        }
        if (!any) return 0;
        if (act(e, e->ev_fired, e->ev_zero)) return -1;
        info->state_events += any;
        *acted = 1;
    }
    int len = snprintf(e->message, sizeof(e->message), "events at one instant did not settle in %d iterations "
                       "(t = %.17g s); witnesses still crossing:", m->max_event_iterations, e->t);
    for (int i = 0; i < n && len > 0 && len < (int)sizeof(e->message) - 64; i++)
        if (e->ev_fired[i] > 0) len += snprintf(e->message + len, sizeof(e->message) - len, " %s", m->indicator_names[i]);
    return -1;
}

/* The located crossing, if any (E1): in model exchange the importer located it, so the
   crossed elements are found from the signs; the others' signs move on. Nothing has
   moved since the last instant if the run is still where that instant left it (an
   element it left on zero does not cross again, E7). */
static int crossing_now(BrcEngine *e, int detect, int *any) {
    const BrcModel *m = e->m;
    int n = m->n_indicators;
    *any = 0;
    if (e->has_pending) {
        memcpy(e->ev_fired, e->pending, sizeof(double) * n);
        e->has_pending = 0;
        for (int i = 0; i < n; i++) *any += e->ev_fired[i] > 0;
        return 0;
    }
    if (!detect || e->settled) return 0;
    fill_history(e, e->t, e->t);
    if (eval_guards(e, e->t, e->xc, e->ev_g, NULL)) return -1;
    for (int i = 0; i < n; i++) {
        e->ev_fired[i] = crossed(m, i, e->signs[i], e->ev_g[i]) ? 1.0 : 0.0;
        *any += e->ev_fired[i] > 0;
    }
    if (!*any)
        for (int i = 0; i < n; i++)
            if (e->ev_g[i] != 0) e->signs[i] = sign_of(e->ev_g[i]);
    return 0;
}

/* One instant (E2): the located crossing, the time events due, the sample tick, event
   iteration; again while a time event becomes due at the same instant. */
static int instant(BrcEngine *e, int detect, BrcEventInfo *info) {
    const BrcModel *m = e->m;
    double t = e->t, tol = time_tol(e, t);
    for (int round = 0;; round++) {
        if (round >= m->max_event_iterations)
            return fail(e, "time events at one instant did not settle", t);
        int acted = 0, hit = 0, first = !e->announced, any = 0, due = 0;
        e->announced = 1;
        if (first && m->n_time_events && announce(e, NULL)) return -1;
        if (m->n_indicators && round == 0) {
            if (crossing_now(e, detect && !first, &any)) return -1;
            if (any) {
                for (int i = 0; i < m->n_indicators; i++)
                    if (e->ev_fired[i] > 0) e->signs[i] = -e->signs[i]; /* they crossed to the other side */
                if (act(e, e->ev_fired, e->ev_zero)) return -1;
                count_state_event(e, info, e->ev_fired);
                info->state_events += any;
                acted = 1;
            }
        }
        for (int i = 0; i < m->n_time_events; i++) {
            e->ev_timed[i] = e->next_times[i] <= t + tol ? 1.0 : 0.0;
            due += e->ev_timed[i] > 0;
        }
        if (due) {
            if (act(e, e->ev_zero, e->ev_timed)) return -1;
            info->time_events += due;
            acted = 1;
        }
        while (e->has_tick && to_time(m, e->next_tick) <= t + tol) {
            if (process_event(e)) return -1;
            info->ticks++;
            hit = 1;
        }
        if (m->n_indicators && (acted || hit || first) && iterate(e, info, &acted)) return -1;
        if (m->n_time_events && (acted || hit) && announce(e, e->ev_timed)) return -1;
        int again = 0;
        for (int i = 0; i < m->n_time_events; i++) again |= e->next_times[i] <= t + tol;
        if (!again) break;
    }
    e->settled = 1;
    e->signals_valid = 0;
    return 0;
}

static int brc_process_due_events(BrcEngine *e) {
    BrcEventInfo info;
    memset(&info, 0, sizeof(info));
    if (instant(e, 0, &info)) return -1;
    if (info.zeno)
        return fail(e, "state events accumulate (Zeno behaviour or chattering); model what happens at the "
                    "accumulation point or add hysteresis", e->t);
    return 0;
}

static int brc_missed_event(const BrcEngine *e, double *event_time) {
    double tk;
    if (!brc_next_event_time(e, &tk)) return 0;
    *event_time = tk;
    return tk < e->t - time_tol(e, e->t);
}

static int brc_completed_step(BrcEngine *e) {
    const BrcModel *m = e->m;
    if (!m->n_indicators || !e->announced || e->settled) return 0;
    fill_history(e, e->t, e->t);
    if (eval_guards(e, e->t, e->xc, e->ev_g, NULL)) return 0;
    int due = 0;
    for (int i = 0; i < m->n_indicators; i++) {
        if (crossed(m, i, e->signs[i], e->ev_g[i])) due = 1;
        else if (e->ev_g[i] != 0) e->signs[i] = sign_of(e->ev_g[i]);
    }
    return due;
}

static int differs(const double *a, const double *b, int n) {
    for (int i = 0; i < n; i++)
        if (a[i] != b[i] && !(isnan(a[i]) && isnan(b[i]))) return 1;
    return 0;
}

/* Model exchange event mode (docs/fmi-export.md, "Events in Model Exchange"). */
static int brc_event_update(BrcEngine *e, BrcEventInfo *info) {
    const BrcModel *m = e->m;
    int nx = m->n_xc;
    memset(info, 0, sizeof(*info));
    if (nx) {
        memcpy(e->ev_xc, e->xc, sizeof(double) * nx);
        if (rhs(e, e->t, e->xc, e->ev_xdot)) return fail(e, "the state derivative is not finite", e->t);
    }
    if (instant(e, 1, info)) return -1;
    /* what changed for the importer's solver: a state, or the derivative at (t, x) */
    if (nx) {
        if (rhs(e, e->t, e->xc, e->xdot)) return fail(e, "the state derivative is not finite", e->t);
        info->values_changed = differs(e->ev_xc, e->xc, nx) || differs(e->ev_xdot, e->xdot, nx);
    }
    info->terminate = info->zeno != NULL;
    info->nominals_changed = 0; /* nominals are constants of the model description */
    info->next_time_defined = brc_next_event_time(e, &info->next_time);
    e->signals_valid = 0;
    return 0;
}

/* ------------------------------------------------------------------ intervals */
/* Integrate e->xc from ta to tb with e's solver; with K > 0 the states at the K
   Chebyshev-Lobatto nodes of [ta, tb] go to e->node_x and the node times to `times`. */
static int integrate_nodes(BrcEngine *e, double ta, double tb, int K, double *times) {
    const BrcModel *m = e->m;
    for (int j = 0; j < K; j++) times[j] = ta + (tb - ta) * m->unit_nodes[j];
    if (K > 0) times[K - 1] = tb;
    if (m->n_xc > 0 && tb > ta) {
        BrcSolver s = {m->n_xc, e->solver, e->rtol, e->atol, e->fixed_step, &e->h_next, &e->n_steps,
                       &e->n_rejected, {e->k[0], e->k[1], e->k[2], e->k[3], e->k[4], e->k[5], e->k[6]},
                       e->ytmp, e->yerr, e->y1};
        int rc = brc_integrate(&s, rhs, e, ta, tb, e->xc, times, K, e->node_x);
        if (rc == -1) return fail(e, "the state derivative became NaN or infinite", ta);
        if (rc == -2) return fail(e, "the step size became too small", ta);
        if (rc == -3) return fail(e, "too many solver steps in one interval", ta);
        if (rc == -4) return fail(e, "the continuous state became NaN or infinite", tb);
    } else {
        for (int j = 0; j < K; j++) memcpy(e->node_x + (size_t)j * m->n_xc, e->xc, sizeof(double) * m->n_xc);
    }
    return 0;
}

/* The guard values at `t` on the flow from (lo, x_lo) (a separate integration: the
   interval's own solver state is left alone). */
static int guards_on_flow(BrcEngine *e, double lo, const double *x_lo, double t, double *g) {
    const BrcModel *m = e->m;
    memcpy(e->loc_x, x_lo, sizeof(double) * m->n_xc);
    if (m->n_xc > 0 && t > lo) {
        double h = e->h_next;
        long long steps = 0, rejected = 0;
        BrcSolver s = {m->n_xc, e->solver, e->rtol, e->atol, e->fixed_step, &h, &steps, &rejected,
                       {e->k[0], e->k[1], e->k[2], e->k[3], e->k[4], e->k[5], e->k[6]}, e->ytmp, e->yerr, e->y1};
        if (brc_integrate(&s, rhs, e, lo, t, e->loc_x, NULL, 0, NULL))
            return fail(e, "the state could not be integrated while locating a crossing", lo);
    }
    return eval_guards(e, t, e->loc_x, g, NULL);
}

static int any_crossed(const BrcModel *m, const double *signs, const double *g) {
    for (int i = 0; i < m->n_indicators; i++)
        if (crossed(m, i, signs[i], g[i])) return 1;
    return 0;
}

/* Narrow the bracket (lo, hi] of the earliest crossing to the event tolerance (E1), by
   the Illinois variant of regula falsi on the flow from the bracket's left node, as
   blockrc's scheduler does; returns the bracket's right end. */
static int locate(BrcEngine *e, double lo, const double *x_lo, double hi, double tol, double *t_star) {
    const BrcModel *m = e->m;
    int n = m->n_indicators, side = 0;
    const double t_node = lo; /* the flow starts at the node, wherever the bracket has moved */
    for (int it = 0; it < m->max_locate_iterations; it++) {
        double width = hi - lo;
        if (width <= tol) break;
        double t_m = INFINITY;
        for (int i = 0; i < n; i++) {
            if (!crossed(m, i, e->loc_s[i], e->loc_ghi[i])) continue;
            double denom = e->loc_fhi[i] - e->loc_flo[i];
            double est = denom != 0 ? lo - e->loc_flo[i] * width / denom : lo + 0.5 * width;
            if (est < t_m) t_m = est;
        }
        if (!isfinite(t_m)) t_m = lo + 0.5 * width;
        /* strictly inside, at least a small fraction from either end */
        double margin = fmin(0.25 * width, fmax(0.5 * tol, 1e-3 * width));
        t_m = fmin(fmax(t_m, lo + margin), hi - margin);
        if (guards_on_flow(e, t_node, x_lo, t_m, e->loc_g)) return -1;
        if (any_crossed(m, e->loc_s, e->loc_g)) {
            hi = t_m;
            memcpy(e->loc_ghi, e->loc_g, sizeof(double) * n);
            memcpy(e->loc_fhi, e->loc_g, sizeof(double) * n);
            if (side == -1)
                for (int i = 0; i < n; i++) e->loc_flo[i] *= 0.5; /* the left end was kept twice */
            side = -1;
        } else {
            lo = t_m;
            memcpy(e->loc_flo, e->loc_g, sizeof(double) * n);
            if (side == 1)
                for (int i = 0; i < n; i++) e->loc_fhi[i] *= 0.5;
            side = 1;
        }
    }
    *t_star = hi;
    return 0;
}

/* The first node of the integrated interval where a guard element crosses (0: none);
   e->loc_s holds the signs before that node, loc_flo / loc_ghi the guard values at the
   node before and at it. */
static int first_crossing(BrcEngine *e, const double *times, int K, int *node) {
    const BrcModel *m = e->m;
    int n = m->n_indicators, nx = m->n_xc;
    memcpy(e->loc_s, e->signs, sizeof(double) * n);
    *node = 0;
    if (eval_guards(e, times[0], e->node_x, e->loc_flo, NULL)) return -1; /* node 0 was seen (E7) */
    for (int j = 1; j < K; j++) {
        if (eval_guards(e, times[j], e->node_x + (size_t)j * nx, e->loc_ghi, NULL)) return -1;
        if (any_crossed(m, e->loc_s, e->loc_ghi)) {
            *node = j;
            return 0;
        }
        for (int i = 0; i < n; i++)
            if (e->loc_ghi[i] != 0) e->loc_s[i] = sign_of(e->loc_ghi[i]);
        memcpy(e->loc_flo, e->loc_ghi, sizeof(double) * n);
    }
    return 0;
}

/* Integrate [ta, tb]; with guards, end it early at the first located crossing, which
   then waits in e->pending for the instant (co-simulation). */
static int interval(BrcEngine *e, double ta, double tb) {
    const BrcModel *m = e->m;
    int K = m->nodes, nd = m->n_delays, ni = m->n_indicators, nx = m->n_xc;
    int K_used = nd > 0 || ni > 0 ? K : 0;
    double times[64];
    fill_history(e, ta, tb);
    if (ni > 0) memcpy(e->loc_xa, e->xc, sizeof(double) * nx);
    if (integrate_nodes(e, ta, tb, K_used, times)) return -1;
    if (ni > 0 && tb > ta) {
        int j;
        if (first_crossing(e, times, K, &j)) return -1;
        if (j > 0) {
            double lo = times[j - 1], tol = m->event_tol * fmax(1.0, fabs(times[j])), t_star;
            memcpy(e->loc_fhi, e->loc_ghi, sizeof(double) * ni);
            /* the trial integrations start from the node before (they write e->loc_x only) */
            if (locate(e, lo, e->node_x + (size_t)(j - 1) * nx, times[j], tol, &t_star)) return -1;
            if (tb - t_star <= tol) t_star = tb; /* at the interval's end: that instant's (E2) */
            if (t_star < tb) {
                memcpy(e->xc, e->loc_xa, sizeof(double) * nx);
                tb = t_star;
                if (integrate_nodes(e, ta, tb, K_used, times)) return -1;
            }
            if (eval_guards(e, tb, e->xc, e->loc_g, NULL)) return -1;
            int any = 0;
            for (int i = 0; i < ni; i++) any |= crossed(m, i, e->loc_s[i], e->loc_g[i]);
            const double *g_fire = any ? e->loc_g : e->loc_ghi; /* landed a hair before: what was located */
            for (int i = 0; i < ni; i++) e->pending[i] = crossed(m, i, e->loc_s[i], g_fire[i]) ? 1.0 : 0.0;
            e->has_pending = 1;
        }
        memcpy(e->signs, e->loc_s, sizeof(double) * ni);
    }
    if (nd > 0) {
        for (int j = 0; j < K; j++) {
            double *sig = e->node_sig + (size_t)j * m->n_sig;
            if (eval_signals(e, times[j], e->node_x + (size_t)j * m->n_xc, sig))
                return fail(e, "the signals could not be evaluated", times[j]);
            for (int i = 0; i < m->n_sig; i++)
                if (!isfinite(sig[i])) return fail(e, "a signal became NaN or infinite", times[j]);
        }
        for (int d = 0; d < nd; d++) {
            const BrcDelay *dl = &m->delays[d];
            BrcTrack *tr = &e->tracks[d];
            double piece[2 + 64 * 64];
            double *row = tr->row <= (int)(sizeof(piece) / sizeof(double)) ? piece : NULL;
            if (!row) return fail(e, "a delayed signal is too wide", ta);
            row[0] = ta;
            row[1] = tb;
            for (int w = 0; w < dl->width; w++)
                for (int c = 0; c < K; c++) {
                    double acc = 0.0;
                    for (int j = 0; j < K; j++)
                        acc += m->fit_matrix[c * K + j] * e->node_sig[(size_t)j * m->n_sig + dl->signal_offset + w];
                    row[2 + w * K + c] = acc;
                }
            if (track_push(tr, row) || add_break(e, tb + dl->delay)) return fail(e, "out of memory", tb);
            track_forget_before(tr, tb - 2 * dl->delay);
        }
    }
    e->t = tb;
    e->settled = 0;
    e->signals_valid = 0;
    return 0;
}

static int brc_advance(BrcEngine *e, double stop) {
    const BrcModel *m = e->m;
    for (;;) {
        double t = e->t;
        if (t >= stop) return 0; /* events at `stop` are the caller's (see brc_engine.h) */
        if (brc_process_due_events(e)) return -1;
        double tb = stop, tk;
        if (brc_next_event_time(e, &tk) && tk < tb) tb = tk;
        double tol = time_tol(e, t);
        pop_breaks_until(e, t + tol);
        if (e->n_breaks && e->breaks[0] < tb - tol) tb = e->breaks[0];
        if (tb - t > m->max_interval * (1 + m->time_tol)) tb = t + m->max_interval;
        if (interval(e, t, tb)) return -1;
    }
}

/* ------------------------------------------------------------------ FMU state */
static int copy_track(BrcTrack *dst, const BrcTrack *src) {
    if (dst->capacity < src->count) {
        double *d = (double *)realloc(dst->data, sizeof(double) * (size_t)(src->count > 0 ? src->count : 1) * src->row);
        if (!d) return -1;
        dst->data = d;
        dst->capacity = src->count > 0 ? src->count : 1;
    }
    dst->row = src->row;
    dst->count = src->count;
    if (src->count) memcpy(dst->data, src->data, sizeof(double) * (size_t)src->count * src->row);
    return 0;
}

static int brc_copy_state(BrcEngine *dst, const BrcEngine *src) {
    const BrcModel *m = src->m;
    if (dst->m != src->m) return -1;
    dst->t = src->t;
    memcpy(dst->xc, src->xc, sizeof(double) * m->n_xc);
    memcpy(dst->xd, src->xd, sizeof(double) * m->n_xd);
    memcpy(dst->held, src->held, sizeof(double) * m->n_held);
    memcpy(dst->p, src->p, sizeof(double) * m->n_p);
    memcpy(dst->ext, src->ext, sizeof(double) * m->n_ext);
    memcpy(dst->ext_rate, src->ext_rate, sizeof(double) * m->n_ext);
    dst->ext_time = src->ext_time;
    dst->has_tick = src->has_tick;
    dst->next_tick = src->next_tick;
    dst->started = src->started;
    dst->phase = src->phase;
    dst->start_time = src->start_time;
    dst->solver = src->solver;
    dst->rtol = src->rtol;
    dst->atol = src->atol;
    dst->fixed_step = src->fixed_step;
    dst->h_next = src->h_next;
    dst->n_steps = src->n_steps;
    dst->n_rejected = src->n_rejected;
    dst->n_events = src->n_events;
    memcpy(dst->signs, src->signs, sizeof(double) * m->n_indicators);
    memcpy(dst->pending, src->pending, sizeof(double) * m->n_indicators);
    memcpy(dst->next_times, src->next_times, sizeof(double) * m->n_time_events);
    dst->announced = src->announced;
    dst->has_pending = src->has_pending;
    dst->settled = src->settled;
    dst->last_state_event = src->last_state_event;
    dst->short_gaps = src->short_gaps;
    dst->signals_valid = 0;
    if (dst->cap_breaks < src->n_breaks) {
        double *b = (double *)realloc(dst->breaks, sizeof(double) * src->n_breaks);
        if (!b) return -1;
        dst->breaks = b;
        dst->cap_breaks = src->n_breaks;
    }
    dst->n_breaks = src->n_breaks;
    if (src->n_breaks) memcpy(dst->breaks, src->breaks, sizeof(double) * src->n_breaks);
    for (int d = 0; d < m->n_delays; d++)
        if (copy_track(&dst->tracks[d], &src->tracks[d])) return -1;
    return 0;
}

static BrcEngine *brc_clone(const BrcEngine *e) {
    BrcEngine *c = brc_new(e->m);
    if (!c) return NULL;
    if (brc_copy_state(c, e)) {
        brc_free(c);
        return NULL;
    }
    return c;
}

/* Serialized layout (doubles): header (magic, format, token hash, size), scalars,
   vectors, breaks, tracks. */
#define BRC_STATE_MAGIC 4242.0
#define BRC_STATE_FORMAT 3.0
#define BRC_HEADER 4
#define BRC_SCALARS 21

/* FNV-1a hash of the instantiation token: a state of another FMU is refused. */
static double token_hash(const char *token) {
    unsigned long h = 2166136261UL;
    for (const unsigned char *c = (const unsigned char *)token; *c; c++) h = ((h ^ *c) * 16777619UL) & 0xffffffffUL;
    return (double)h;
}

static size_t brc_serialized_size(const BrcEngine *e) {
    const BrcModel *m = e->m;
    size_t n = BRC_HEADER + BRC_SCALARS + m->n_xc + m->n_xd + m->n_held + m->n_p + 2 * (size_t)m->n_ext +
               2 * (size_t)m->n_indicators + m->n_time_events + e->n_breaks;
    for (int d = 0; d < m->n_delays; d++) n += 1 + (size_t)e->tracks[d].count * e->tracks[d].row;
    return n;
}

static void brc_serialize(const BrcEngine *e, double *out) {
    const BrcModel *m = e->m;
    double head[BRC_HEADER + BRC_SCALARS] = {
        BRC_STATE_MAGIC, BRC_STATE_FORMAT, token_hash(m->token), (double)brc_serialized_size(e),
        e->t, e->ext_time, (double)e->has_tick, (double)e->next_tick, (double)e->started, (double)e->phase,
        e->start_time, (double)e->solver, e->rtol, e->atol, e->fixed_step, e->h_next, (double)e->n_events,
        (double)e->n_steps, (double)e->n_rejected, (double)e->n_breaks, (double)e->announced,
        (double)e->has_pending, e->last_state_event, (double)e->short_gaps, (double)e->settled};
    size_t k = 0;
    memcpy(out, head, sizeof(head));
    k += BRC_HEADER + BRC_SCALARS;
#define PUT(ptr, n) do { memcpy(out + k, (ptr), sizeof(double) * (size_t)(n)); k += (size_t)(n); } while (0)
    PUT(e->xc, m->n_xc);
    PUT(e->xd, m->n_xd);
    PUT(e->held, m->n_held);
    PUT(e->p, m->n_p);
    PUT(e->ext, m->n_ext);
    PUT(e->ext_rate, m->n_ext);
    PUT(e->signs, m->n_indicators);
    PUT(e->pending, m->n_indicators);
    PUT(e->next_times, m->n_time_events);
    PUT(e->breaks, e->n_breaks);
    for (int d = 0; d < m->n_delays; d++) {
        out[k++] = (double)e->tracks[d].count;
        PUT(e->tracks[d].data, (size_t)e->tracks[d].count * e->tracks[d].row);
    }
#undef PUT
}

static int brc_deserialize(BrcEngine *e, const double *in, size_t n) {
    const BrcModel *m = e->m;
    if (n < BRC_HEADER + BRC_SCALARS || in[0] != BRC_STATE_MAGIC || in[1] != BRC_STATE_FORMAT ||
        in[2] != token_hash(m->token) || (size_t)in[3] != n)
        return -1;
    const double *s = in + BRC_HEADER;
    e->t = s[0];
    e->ext_time = s[1];
    e->has_tick = (int)s[2];
    e->next_tick = (long long)s[3];
    e->started = (int)s[4];
    e->phase = (int)s[5];
    e->start_time = s[6];
    e->solver = (int)s[7];
    e->rtol = s[8];
    e->atol = s[9];
    e->fixed_step = s[10];
    e->h_next = s[11];
    e->n_events = (long long)s[12];
    e->n_steps = (long long)s[13];
    e->n_rejected = (long long)s[14];
    int nb = (int)s[15];
    e->announced = (int)s[16];
    e->has_pending = (int)s[17];
    e->last_state_event = s[18];
    e->short_gaps = (long long)s[19];
    e->settled = (int)s[20];
    e->signals_valid = 0;
    size_t k = BRC_HEADER + BRC_SCALARS;
#define GET(ptr, cnt) do { if (k + (size_t)(cnt) > n) return -1; memcpy((ptr), in + k, sizeof(double) * (size_t)(cnt)); k += (size_t)(cnt); } while (0)
    GET(e->xc, m->n_xc);
    GET(e->xd, m->n_xd);
    GET(e->held, m->n_held);
    GET(e->p, m->n_p);
    GET(e->ext, m->n_ext);
    GET(e->ext_rate, m->n_ext);
    GET(e->signs, m->n_indicators);
    GET(e->pending, m->n_indicators);
    GET(e->next_times, m->n_time_events);
    e->n_breaks = 0;
    for (int i = 0; i < nb; i++) {
        if (k >= n || add_break(e, in[k])) return -1;
        k++;
    }
    for (int d = 0; d < m->n_delays; d++) {
        BrcTrack *tr = &e->tracks[d];
        if (k >= n) return -1;
        int count = (int)in[k++];
        tr->count = 0;
        for (int j = 0; j < count; j++) {
            if (k + tr->row > n || track_push(tr, in + k)) return -1;
            k += tr->row;
        }
    }
#undef GET
    return k == n ? 0 : -1;
}

#endif /* BRC_UNITY_BUILD */
