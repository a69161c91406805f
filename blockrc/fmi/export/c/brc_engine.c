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

static int brc_next_event_time(const BrcEngine *e, double *time) {
    if (!e->has_tick) return 0;
    *time = to_time(e->m, e->next_tick);
    return 1;
}

static double brc_snap_to_tick(const BrcEngine *e, double stop) {
    double tk;
    if (brc_next_event_time(e, &tk) && fabs(tk - stop) <= 1e-12 * fmax(1.0, fabs(stop))) return tk;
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
    e->t = t;
    e->signals_valid = 0;
}

static void brc_set_states(BrcEngine *e, const double *x) {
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
    long long sz_arg = 0, sz_res = 0, sz_iw = 0, sz_w = 0;
    const BrcFunction *fns[6] = {&m->signals, &m->ode, m->signal_rates, &m->directional, &m->adjoint,
                                 m->indicators};
    for (int i = 0; i < 6 + m->n_events; i++) {
        const BrcFunction *f = i < 6 ? fns[i] : &m->events[i - 6];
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
        !e->sens_sig || !e->sens_xdot || !e->arg || !e->res || !e->iw || !e->w) {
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
                      e->ev_xdot, e->seed_xc, e->seed_ext, e->sens_sig, e->sens_xdot, e->w};
    for (size_t i = 0; i < sizeof(bufs) / sizeof(bufs[0]); i++) free(bufs[i]);
    for (int i = 0; i < 7; i++) free(e->k[i]);
    free((void *)e->arg);
    free(e->res);
    free(e->iw);
    free(e);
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

static int brc_process_due_events(BrcEngine *e) {
    while (e->has_tick && to_time(e->m, e->next_tick) <= e->t)
        if (process_event(e)) return -1;
    e->signals_valid = 0;
    return 0;
}

static int brc_missed_event(const BrcEngine *e, double *tick_time) {
    if (!e->has_tick) return 0;
    double tk = to_time(e->m, e->next_tick);
    *tick_time = tk;
    return tk < e->t - 1e-12 * fmax(1.0, fabs(e->t));
}

static int differs(const double *a, const double *b, int n) {
    for (int i = 0; i < n; i++)
        if (a[i] != b[i] && !(isnan(a[i]) && isnan(b[i]))) return 1;
    return 0;
}

/* One event iteration (docs/fmi-export.md, "Events in Model Exchange"). */
static int brc_event_update(BrcEngine *e, BrcEventInfo *info) {
    const BrcModel *m = e->m;
    int nx = m->n_xc;
    memset(info, 0, sizeof(*info));
    if (nx) {
        memcpy(e->ev_xc, e->xc, sizeof(double) * nx);
        if (rhs(e, e->t, e->xc, e->ev_xdot)) return fail(e, "the state derivative is not finite", e->t);
    }
    /* 1. the time events due now: every rate that hits at this tick, in one event function */
    long long before = e->n_events;
    if (brc_process_due_events(e)) return -1;
    info->ticks = e->n_events - before;
    /* 2. state events: the resets of the event indicators whose sign changed go here
          (m->n_indicators = 0 today); a reset that makes another indicator cross sets
          info->discrete_states_need_update. */
    /* 3. what changed for the importer's solver */
    if (nx) {
        if (rhs(e, e->t, e->xc, e->xdot)) return fail(e, "the state derivative is not finite", e->t);
        info->values_changed = differs(e->ev_xc, e->xc, nx) || differs(e->ev_xdot, e->xdot, nx);
    }
    info->nominals_changed = 0; /* nominals are constants of the model description */
    info->next_time_defined = brc_next_event_time(e, &info->next_time);
    e->signals_valid = 0;
    return 0;
}

/* ------------------------------------------------------------------ intervals */
static int interval(BrcEngine *e, double ta, double tb) {
    const BrcModel *m = e->m;
    int K = m->nodes, nd = m->n_delays;
    double times[64];
    fill_history(e, ta, tb);
    if (nd > 0) {
        for (int j = 0; j < K; j++) times[j] = ta + (tb - ta) * m->unit_nodes[j];
        times[K - 1] = tb;
    }
    if (m->n_xc > 0 && tb > ta) {
        BrcSolver s = {m->n_xc, e->solver, e->rtol, e->atol, e->fixed_step, &e->h_next, &e->n_steps,
                       &e->n_rejected, {e->k[0], e->k[1], e->k[2], e->k[3], e->k[4], e->k[5], e->k[6]},
                       e->ytmp, e->yerr, e->y1};
        int rc = brc_integrate(&s, rhs, e, ta, tb, e->xc, times, nd > 0 ? K : 0, e->node_x);
        if (rc == -1) return fail(e, "the state derivative became NaN or infinite", ta);
        if (rc == -2) return fail(e, "the step size became too small", ta);
        if (rc == -3) return fail(e, "too many solver steps in one interval", ta);
        if (rc == -4) return fail(e, "the continuous state became NaN or infinite", tb);
    } else if (nd > 0) {
        for (int j = 0; j < K; j++) memcpy(e->node_x + (size_t)j * m->n_xc, e->xc, sizeof(double) * m->n_xc);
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
    e->signals_valid = 0;
    return 0;
}

static int brc_advance(BrcEngine *e, double stop) {
    const BrcModel *m = e->m;
    for (;;) {
        double t = e->t;
        if (t >= stop) return 0; /* events at `stop` are the caller's (see brc_engine.h) */
        if (brc_process_due_events(e)) return -1;
        double tb = stop;
        if (e->has_tick) {
            double tk = to_time(m, e->next_tick);
            if (tk < tb) tb = tk;
        }
        double tol = 1e-12 * fmax(1.0, fabs(t));
        pop_breaks_until(e, t + tol);
        if (e->n_breaks && e->breaks[0] < tb - tol) tb = e->breaks[0];
        if (tb - t > m->max_interval * (1 + 1e-12)) tb = t + m->max_interval;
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
#define BRC_STATE_FORMAT 2.0
#define BRC_HEADER 4
#define BRC_SCALARS 16

/* FNV-1a hash of the instantiation token: a state of another FMU is refused. */
static double token_hash(const char *token) {
    unsigned long h = 2166136261UL;
    for (const unsigned char *c = (const unsigned char *)token; *c; c++) h = ((h ^ *c) * 16777619UL) & 0xffffffffUL;
    return (double)h;
}

static size_t brc_serialized_size(const BrcEngine *e) {
    const BrcModel *m = e->m;
    size_t n = BRC_HEADER + BRC_SCALARS + m->n_xc + m->n_xd + m->n_held + m->n_p + 2 * (size_t)m->n_ext +
               e->n_breaks;
    for (int d = 0; d < m->n_delays; d++) n += 1 + (size_t)e->tracks[d].count * e->tracks[d].row;
    return n;
}

static void brc_serialize(const BrcEngine *e, double *out) {
    const BrcModel *m = e->m;
    double head[BRC_HEADER + BRC_SCALARS] = {
        BRC_STATE_MAGIC, BRC_STATE_FORMAT, token_hash(m->token), (double)brc_serialized_size(e),
        e->t, e->ext_time, (double)e->has_tick, (double)e->next_tick, (double)e->started, (double)e->phase,
        e->start_time, (double)e->solver, e->rtol, e->atol, e->fixed_step, e->h_next, (double)e->n_events,
        (double)e->n_steps, (double)e->n_rejected, (double)e->n_breaks};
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
    e->signals_valid = 0;
    size_t k = BRC_HEADER + BRC_SCALARS;
#define GET(ptr, cnt) do { if (k + (size_t)(cnt) > n) return -1; memcpy((ptr), in + k, sizeof(double) * (size_t)(cnt)); k += (size_t)(cnt); } while (0)
    GET(e->xc, m->n_xc);
    GET(e->xd, m->n_xd);
    GET(e->held, m->n_held);
    GET(e->p, m->n_p);
    GET(e->ext, m->n_ext);
    GET(e->ext_rate, m->n_ext);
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
