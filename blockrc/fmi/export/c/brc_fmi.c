/* brc_fmi.c -- what the FMI 2 and FMI 3 functions have in common (see brc_fmi.h).
 * Compiled only as part of fmu.c (on its own this file is empty), after model.c. */
#ifdef BRC_UNITY_BUILD
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "brc_access.h"
#include "brc_fmi.h"

static const char *const LOG_CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusError"};

/* ------------------------------------------------------------------ logging */
static void brc_log(const BrcInstance *c, int status, const char *category, const char *fmt, ...) {
    if (!c->emit) return;
    if (status == BRC_OK && !c->log_events) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->emit(c, status, category, buf);
}

static int brc_report_failure(BrcInstance *c, const char *function) {
    if (strstr(c->e->message, "(t = ")) brc_log(c, BRC_ERROR, "logStatusError", "%s: %s", function, c->e->message);
    else brc_log(c, BRC_ERROR, "logStatusError", "%s: %s (t = %.17g s)", function, c->e->message, c->e->t);
    return BRC_ERROR;
}

static int brc_engine_error(BrcInstance *c, const char *function) {
    brc_log(c, BRC_ERROR, "logStatusError", "%s: %s", function, c->e->message);
    c->e->phase = BRC_PHASE_ERROR;
    return BRC_ERROR;
}

static int brc_refuse(BrcInstance *c, const char *function, const char *what) {
    brc_log(c, BRC_ERROR, "logStatusError", "%s: %s", function, what);
    return BRC_ERROR;
}

/* ------------------------------------------------------------------ life cycle */
static int brc_can_instantiate(int cosim, const char *token, const char *token_word, const char *function,
                               char *why, size_t n_why) {
    if (!token || strcmp(token, brc_model.token) != 0) {
        snprintf(why, n_why, "%s: wrong %s %s, expected %s", function, token_word, token ? token : "(null)",
                 brc_model.token);
        return -1;
    }
    if (!(brc_model.interfaces & (cosim ? BRC_CO_SIMULATION : BRC_MODEL_EXCHANGE))) {
        snprintf(why, n_why, "%s: this FMU provides no %s interface", function,
                 cosim ? "Co-Simulation" : "Model Exchange");
        return -1;
    }
    return 0;
}

static int brc_init_instance(BrcInstance *c, const char *name, int cosim, int logging_on, brc_emit_fn emit) {
    c->e = brc_new(&brc_model);
    if (!c->e) return -1;
    snprintf(c->name, sizeof(c->name), "%s", name ? name : brc_model.identifier);
    c->cosim = cosim;
    c->log_events = logging_on;
    c->emit = emit;
    return 0;
}

static void brc_free_instance(BrcInstance *c) { brc_free(c->e); }

static int brc_set_debug_logging(BrcInstance *c, int logging_on, size_t n, const char *const categories[],
                                 const char *function) {
    int events = 0;
    for (size_t i = 0; i < n; i++) {
        int known = 0;
        for (size_t k = 0; k < sizeof(LOG_CATEGORIES) / sizeof(LOG_CATEGORIES[0]); k++)
            if (categories[i] && strcmp(categories[i], LOG_CATEGORIES[k]) == 0) known = 1;
        if (!known) {
            brc_log(c, BRC_ERROR, "logStatusError", "%s: unknown log category %s (known: logEvents, "
                    "logStatusWarning, logStatusError)", function, categories[i] ? categories[i] : "(null)");
            return BRC_ERROR;
        }
        if (strcmp(categories[i], "logEvents") == 0) events = 1;
    }
    c->log_events = logging_on && (n == 0 || events);
    return BRC_OK;
}

static int brc_setup(BrcInstance *c, int tolerance_defined, double tolerance, double start_time,
                     int stop_time_defined, double stop_time) {
    (void)stop_time_defined;
    (void)stop_time;
    c->e->start_time = start_time;
    brc_set_time(c->e, start_time);
    if (tolerance_defined && tolerance > 0) {
        c->e->rtol = tolerance;
        c->e->atol = tolerance * 1e-2;
    }
    return BRC_OK;
}

static int brc_enter_initialization(BrcInstance *c) {
    c->e->phase = BRC_PHASE_INITIALIZATION;
    c->e->signals_valid = 0;
    return BRC_OK;
}

static int brc_exit_initialization(BrcInstance *c, const char *function) {
    if (brc_start(c->e)) return brc_engine_error(c, function);
    if (c->cosim && brc_model.eager_events && brc_process_due_events(c->e)) return brc_engine_error(c, function);
    c->e->phase = BRC_PHASE_RUNNING;
    return BRC_OK;
}

/* ------------------------------------------------------------------ values */
static int brc_get_values(BrcInstance *c, const unsigned int *vr, size_t nvr, double *values, size_t n,
                          const char *function) {
    return brc_get_real(c->e, vr, nvr, values, n) ? brc_report_failure(c, function) : BRC_OK;
}

static int brc_set_values(BrcInstance *c, const unsigned int *vr, size_t nvr, const double *values, size_t n,
                          const char *function) {
    return brc_set_real(c->e, vr, nvr, values, n) ? brc_report_failure(c, function) : BRC_OK;
}

static int brc_no_variables(BrcInstance *c, size_t nvr, const char *function) {
    return nvr == 0 ? BRC_OK : brc_refuse(c, function, "the model has no such variables");
}

/* ------------------------------------------------------------------ FMU state */
static int brc_get_state(BrcInstance *c, void **state, const char *function) {
    if (*state) return brc_copy_state((BrcEngine *)*state, c->e) ? brc_refuse(c, function, "out of memory") : BRC_OK;
    BrcEngine *copy = brc_clone(c->e);
    if (!copy) return brc_refuse(c, function, "out of memory");
    *state = copy;
    return BRC_OK;
}

/* Also into an instance that was never initialised: the state carries the phase. */
static int brc_set_state(BrcInstance *c, const void *state, const char *function) {
    if (!state || brc_copy_state(c->e, (const BrcEngine *)state))
        return brc_refuse(c, function, "not a state of this FMU");
    return BRC_OK;
}

static void brc_free_state(void **state) {
    if (state && *state) {
        brc_free((BrcEngine *)*state);
        *state = NULL;
    }
}

static size_t brc_state_bytes(const void *state) { return sizeof(double) * brc_serialized_size((const BrcEngine *)state); }

static int brc_serialize_state(BrcInstance *c, const void *state, unsigned char *bytes, size_t size,
                               const char *function) {
    const BrcEngine *s = (const BrcEngine *)state;
    size_t n = brc_serialized_size(s);
    if (size < sizeof(double) * n) return brc_refuse(c, function, "buffer too small");
    double *buf = (double *)malloc(sizeof(double) * n);
    if (!buf) return brc_refuse(c, function, "out of memory");
    brc_serialize(s, buf);
    memcpy(bytes, buf, sizeof(double) * n);
    free(buf);
    return BRC_OK;
}

static int brc_deserialize_state(BrcInstance *c, const unsigned char *bytes, size_t size, void **state,
                                 const char *function) {
    BrcEngine *s = brc_new(&brc_model);
    double *buf = (double *)malloc(size > 0 ? size : 1);
    if (!s || !buf) {
        brc_free(s);
        free(buf);
        return brc_refuse(c, function, "out of memory");
    }
    memcpy(buf, bytes, size);
    int rc = brc_deserialize(s, buf, size / sizeof(double));
    free(buf);
    if (rc) {
        brc_free(s);
        return brc_refuse(c, function, "not a serialized state of this FMU");
    }
    if (*state) brc_free((BrcEngine *)*state);
    *state = s;
    return BRC_OK;
}

/* ------------------------------------------------------------------ model exchange */
static int brc_update_discrete_states(BrcInstance *c, BrcEventInfo *info, const char *function) {
    BrcEngine *e = c->e;
    if (brc_event_update(e, info)) return brc_engine_error(c, function);
    if (info->ticks)
        brc_log(c, BRC_OK, "logEvents", "%s: sample tick at t = %.17g s%s", function, e->t,
                info->values_changed ? ", the state derivative jumps" : "");
    if (info->state_events || info->time_events)
        brc_log(c, BRC_OK, "logEvents", "%s: %lld state and %lld time events at t = %.17g s%s", function,
                info->state_events, info->time_events, e->t,
                info->values_changed ? ", the states or the state derivative jump" : "");
    if (info->zeno) {
        brc_log(c, BRC_WARNING, "logStatusWarning", "%s: state events accumulate at t = %.17g s (Zeno behaviour "
                "or chattering), %d in a row less than %g s apart, last from %s; the simulation is terminated",
                function, e->t, brc_model.zeno_events, brc_model.zeno_gap, info->zeno);
        return BRC_WARNING;
    }
    return BRC_OK;
}

static int brc_completed_integrator_step(BrcInstance *c, int *enter_event_mode, int *terminate,
                                         const char *function) {
    double t_event;
    *terminate = 0;
    *enter_event_mode = brc_completed_step(c->e);
    if (brc_missed_event(c->e, &t_event)) {
        brc_log(c, BRC_WARNING, "logStatusWarning", "%s: the integrator stepped to t = %.17g s over the time "
                "event at %.17g s (nextEventTime)", function, c->e->t, t_event);
        return BRC_WARNING;
    }
    return BRC_OK;
}

static int brc_check_states(BrcInstance *c, size_t nx, const char *function) {
    if (nx == (size_t)brc_model.n_xc) return BRC_OK;
    brc_log(c, BRC_ERROR, "logStatusError", "%s: expected %d states, got %zu", function, brc_model.n_xc, nx);
    return BRC_ERROR;
}

static int brc_set_continuous_states(BrcInstance *c, const double *x, size_t nx, const char *function) {
    if (brc_check_states(c, nx, function)) return BRC_ERROR;
    brc_set_states(c->e, x);
    return BRC_OK;
}

static int brc_get_continuous_states(BrcInstance *c, double *x, size_t nx, const char *function) {
    if (brc_check_states(c, nx, function)) return BRC_ERROR;
    if (nx) memcpy(x, c->e->xc, sizeof(double) * nx);
    return BRC_OK;
}

static int brc_get_derivatives(BrcInstance *c, double *dx, size_t nx, const char *function) {
    if (brc_check_states(c, nx, function)) return BRC_ERROR;
    if (brc_derivatives(c->e)) return brc_engine_error(c, function);
    if (nx) memcpy(dx, c->e->xdot, sizeof(double) * nx);
    return BRC_OK;
}

static int brc_get_nominals(BrcInstance *c, double *nominals, size_t nx, const char *function) {
    if (brc_check_states(c, nx, function)) return BRC_ERROR;
    if (nx) memcpy(nominals, brc_model.xc_nominal, sizeof(double) * nx);
    return BRC_OK;
}

static int brc_get_event_indicators(BrcInstance *c, double *z, size_t n, const char *function) {
    return brc_event_indicators(c->e, z, n) ? brc_report_failure(c, function) : BRC_OK;
}

/* ------------------------------------------------------------------ co-simulation */
static int brc_do_step(BrcInstance *c, double current, double step, const char *function) {
    BrcEngine *e = c->e;
    if (e->phase != BRC_PHASE_RUNNING) return brc_refuse(c, function, "the FMU is not initialized");
    if (step < 0) {
        brc_log(c, BRC_ERROR, "logStatusError", "%s: negative step size %g", function, step);
        return BRC_ERROR;
    }
    int status = BRC_OK;
    if (fabs(current - e->t) > 1e-9 * fmax(1.0, fabs(e->t))) {
        brc_log(c, BRC_WARNING, "logStatusWarning", "%s: currentCommunicationPoint %.17g s is not the FMU's "
                "time %.17g s; stepping from the FMU's time", function, current, e->t);
        status = BRC_WARNING;
    }
    double stop = brc_snap_to_tick(e, current + step);
    if (brc_advance(e, stop)) return brc_engine_error(c, function);
    if (brc_model.eager_events && brc_process_due_events(e)) return brc_engine_error(c, function);
    return status;
}

static int brc_output_derivatives(BrcInstance *c, const unsigned int *vr, size_t nvr, const int *order,
                                  double *values, size_t n, const char *function) {
    long count = brc_value_count(c->e, vr, nvr);
    if (count < 0 || (size_t)count != n) return brc_refuse(c, function, "wrong number of values");
    double *rates = (double *)malloc(sizeof(double) * (brc_model.n_sig + 1));
    if (!rates) return brc_refuse(c, function, "out of memory");
    if (brc_signal_rates(c->e, rates)) {
        free(rates);
        return brc_report_failure(c, function);
    }
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = &brc_model.vars[vr[i]];
        if (v->kind != BRC_VAR_OUTPUT || order[i] != 1) {
            free(rates);
            return brc_refuse(c, function, "only first derivatives of outputs");
        }
        for (int j = 0; j < v->count; j++) values[k++] = rates[v->index[j]];
    }
    free(rates);
    return BRC_OK;
}

#endif /* BRC_UNITY_BUILD */
