/* brc_access.c -- FMI variables by value reference (see brc_access.h).
 * Compiled only as part of fmu.c (on its own this file is empty). */
#ifdef BRC_UNITY_BUILD
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "brc_access.h"

static int access_fail(BrcEngine *e, const char *fmt, const char *name, double value, double bound) {
    snprintf(e->message, sizeof(e->message), fmt, name, value, bound);
    return -1;
}

static const BrcVariable *lookup(BrcEngine *e, unsigned int vr) {
    if (vr >= (unsigned int)e->m->n_vars) {
        snprintf(e->message, sizeof(e->message), "unknown value reference %u", vr);
        return NULL;
    }
    return &e->m->vars[vr];
}

static long brc_value_count(BrcEngine *e, const unsigned int *vr, size_t nvr) {
    long n = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = lookup(e, vr[i]);
        if (!v) return -1;
        n += v->count;
    }
    return n;
}

static int check_count(BrcEngine *e, const unsigned int *vr, size_t nvr, size_t n_values) {
    long n = brc_value_count(e, vr, nvr);
    if (n < 0) return -1;
    if ((size_t)n != n_values) {
        snprintf(e->message, sizeof(e->message), "%zu values given for %ld scalar values of the variables",
                 n_values, n);
        return -1;
    }
    return 0;
}

static int brc_get_real(BrcEngine *e, const unsigned int *vr, size_t nvr, double *values, size_t n_values) {
    if (check_count(e, vr, nvr, n_values)) return -1;
    int derivatives_done = 0, indicators_done = 0;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = &e->m->vars[vr[i]];
        if (v->kind == BRC_VAR_OUTPUT && brc_signals(e)) return -1;
        if (v->kind == BRC_VAR_DERIVATIVE && !derivatives_done) {
            if (brc_derivatives(e)) return -1;
            derivatives_done = 1;
        }
        if (v->kind == BRC_VAR_INDICATOR && !indicators_done) {
            if (brc_event_indicators(e, e->ev_g, (size_t)e->m->n_indicators)) return -1;
            indicators_done = 1;
        }
        for (int j = 0; j < v->count; j++, k++) {
            int at = v->index[j];
            switch (v->kind) {
            case BRC_VAR_TIME: values[k] = e->t; break;
            case BRC_VAR_INPUT: values[k] = e->ext[at] + (e->t - e->ext_time) * e->ext_rate[at]; break;
            case BRC_VAR_OUTPUT: values[k] = e->sig[at]; break;
            case BRC_VAR_PARAMETER: values[k] = e->p[at]; break;
            case BRC_VAR_STATE: values[k] = e->xc[at]; break;
            case BRC_VAR_DERIVATIVE: values[k] = e->xdot[at]; break;
            case BRC_VAR_INDICATOR: values[k] = e->ev_g[at]; break;
            }
        }
    }
    return 0;
}

static int brc_set_real(BrcEngine *e, const unsigned int *vr, size_t nvr, const double *values, size_t n_values) {
    if (check_count(e, vr, nvr, n_values)) return -1;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = &e->m->vars[vr[i]];
        if (v->kind == BRC_VAR_STATE && e->phase != BRC_PHASE_INSTANTIATED && e->phase != BRC_PHASE_INITIALIZATION) {
            snprintf(e->message, sizeof(e->message),
                     "the state %s can only be set before initialization (use fmiSetContinuousStates)", v->name);
            return -1;
        }
        if (v->kind != BRC_VAR_INPUT && v->kind != BRC_VAR_PARAMETER && v->kind != BRC_VAR_STATE) {
            snprintf(e->message, sizeof(e->message), "%s (value reference %u) is not settable", v->name, vr[i]);
            return -1;
        }
        for (int j = 0; j < v->count; j++) {
            double x = values[k + j];
            if (isnan(x) && (v->min > -DBL_MAX || v->max < DBL_MAX)) {
                snprintf(e->message, sizeof(e->message), "%s = NaN is outside its range [%.17g, %.17g]", v->name,
                         v->min, v->max);
                return -1;
            }
            if (x < v->min) return access_fail(e, "%s = %.17g is below its minimum %.17g", v->name, x, v->min);
            if (x > v->max) return access_fail(e, "%s = %.17g is above its maximum %.17g", v->name, x, v->max);
        }
        for (int j = 0; j < v->count; j++, k++) {
            int at = v->index[j];
            switch (v->kind) {
            case BRC_VAR_INPUT: brc_set_input(e, at, values[k]); break;
            case BRC_VAR_PARAMETER: e->p[at] = values[k]; break;
            case BRC_VAR_STATE: e->xc[at] = values[k]; break;
            default: break;
            }
        }
    }
    e->signals_valid = 0;
    return 0;
}

/* The seeds of `vars` (knowns: inputs and states) from / into a flat vector. */
static int known_slot(BrcEngine *e, const BrcVariable *v, int j, double **slot) {
    if (v->kind == BRC_VAR_INPUT) *slot = &e->seed_ext[v->index[j]];
    else if (v->kind == BRC_VAR_STATE) *slot = &e->seed_xc[v->index[j]];
    else {
        snprintf(e->message, sizeof(e->message), "%s cannot be a known of a derivative (only inputs and "
                 "continuous states)", v->name);
        return -1;
    }
    return 0;
}

static int unknown_slot(BrcEngine *e, const BrcVariable *v, int j, double **slot) {
    if (v->kind == BRC_VAR_OUTPUT) *slot = &e->sens_sig[v->index[j]];
    else if (v->kind == BRC_VAR_DERIVATIVE) *slot = &e->sens_xdot[v->index[j]];
    else {
        snprintf(e->message, sizeof(e->message), "%s cannot be an unknown of a derivative (only outputs and "
                 "state derivatives)", v->name);
        return -1;
    }
    return 0;
}

static void clear_seeds(BrcEngine *e) {
    const BrcModel *m = e->m;
    memset(e->seed_xc, 0, sizeof(double) * (m->n_xc > 0 ? m->n_xc : 1));
    memset(e->seed_ext, 0, sizeof(double) * (m->n_ext + 1));
    memset(e->sens_sig, 0, sizeof(double) * (m->n_sig + 1));
    memset(e->sens_xdot, 0, sizeof(double) * (m->n_xc > 0 ? m->n_xc : 1));
}

typedef int (*slot_fn)(BrcEngine *, const BrcVariable *, int, double **);

/* Add the values of `vals` into the slots of the variables vr (seeding), or read them out. */
static int scatter(BrcEngine *e, const unsigned int *vr, size_t nvr, slot_fn slot, const double *in, double *out) {
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = &e->m->vars[vr[i]];
        for (int j = 0; j < v->count; j++, k++) {
            double *s;
            if (slot(e, v, j, &s)) return -1;
            if (in) *s += in[k];
            else out[k] = *s;
        }
    }
    return 0;
}

static int brc_directional_derivative(BrcEngine *e, const unsigned int *unknowns, size_t n_unknowns,
                                      const unsigned int *knowns, size_t n_knowns, const double *seed,
                                      size_t n_seed, double *sensitivity, size_t n_sensitivity) {
    if (check_count(e, knowns, n_knowns, n_seed) || check_count(e, unknowns, n_unknowns, n_sensitivity)) return -1;
    clear_seeds(e);
    if (scatter(e, knowns, n_knowns, known_slot, seed, NULL)) return -1;
    if (brc_directional(e)) return -1;
    return scatter(e, unknowns, n_unknowns, unknown_slot, NULL, sensitivity);
}

static int brc_adjoint_derivative(BrcEngine *e, const unsigned int *unknowns, size_t n_unknowns,
                                  const unsigned int *knowns, size_t n_knowns, const double *seed, size_t n_seed,
                                  double *sensitivity, size_t n_sensitivity) {
    if (check_count(e, unknowns, n_unknowns, n_seed) || check_count(e, knowns, n_knowns, n_sensitivity)) return -1;
    clear_seeds(e);
    if (scatter(e, unknowns, n_unknowns, unknown_slot, seed, NULL)) return -1;
    if (brc_adjoint(e)) return -1;
    return scatter(e, knowns, n_knowns, known_slot, NULL, sensitivity);
}

#endif /* BRC_UNITY_BUILD */
