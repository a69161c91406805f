/* fmi2_functions.c -- the FMI 2.0 API of every blockrc FMU (ME and CS), shared by all
 * exports. The model itself is the generated `brc_model` (brc_model.h); its run-time
 * is brc_engine.c.
 *
 * Supported: Model Exchange (derivatives, outputs, time events at sample ticks),
 * Co-Simulation (embedded solver, doStep landing on sample ticks, input
 * derivatives of order 1, output derivatives of order 1 when exported with them),
 * get/set/serialize FMU state. Not supported: directional derivatives,
 * asynchronous steps, integer/boolean/string variables (the model has none).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "brc_engine.h"

#define CO_SIMULATION(c) ((c)->type == fmi2CoSimulation)

typedef enum { ST_INSTANTIATED, ST_INITIALIZATION, ST_RUNNING, ST_TERMINATED, ST_ERROR } Fmi2State;

typedef struct {
    BrcEngine *e;
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Type type;
    int logging;
    Fmi2State state;
    double start_time;
    int signals_valid;
} Fmi2Instance;

static void log_msg(Fmi2Instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    if (!c->cb.logger) return;
    if (status == fmi2OK && !c->logging) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", buf);
}

static fmi2Status engine_error(Fmi2Instance *c, const char *function) {
    log_msg(c, fmi2Error, "logStatusError", "%s: %s", function, c->e->message);
    c->state = ST_ERROR;
    return fmi2Error;
}

static const BrcVariable *variable(Fmi2Instance *c, fmi2ValueReference vr, const char *function) {
    if (vr >= (fmi2ValueReference)brc_model.n_vars) {
        log_msg(c, fmi2Error, "logStatusError", "%s: unknown value reference %u", function, (unsigned)vr);
        return NULL;
    }
    return &brc_model.vars[vr];
}

/* ------------------------------------------------------------------ common */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    (void)n;
    (void)categories;
    ((Fmi2Instance *)comp)->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!fmuGUID || strcmp(fmuGUID, brc_model.token) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: wrong GUID %s, expected %s", fmuGUID ? fmuGUID : "(null)",
                          brc_model.token);
        return NULL;
    }
    Fmi2Instance *c = (Fmi2Instance *)calloc(1, sizeof(Fmi2Instance));
    if (!c) return NULL;
    c->e = brc_new(&brc_model);
    if (!c->e) {
        free(c);
        return NULL;
    }
    c->cb = *functions;
    snprintf(c->name, sizeof(c->name), "%s", instanceName ? instanceName : brc_model.identifier);
    c->type = fmuType;
    c->logging = loggingOn;
    c->state = ST_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (!c) return;
    brc_free(c->e);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    (void)stopTimeDefined;
    (void)stopTime;
    c->start_time = startTime;
    c->e->t = startTime;
    if (toleranceDefined && tolerance > 0) {
        c->e->rtol = tolerance;
        c->e->atol = tolerance * 1e-2;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    c->state = ST_INITIALIZATION;
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_start(c->e, c->start_time)) return engine_error(c, "fmi2ExitInitializationMode");
    if (CO_SIMULATION(c) && brc_model.eager_events && brc_process_due_events(c->e))
        return engine_error(c, "fmi2ExitInitializationMode");
    c->state = ST_RUNNING;
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    ((Fmi2Instance *)comp)->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    brc_reset(c->e);
    c->state = ST_INSTANTIATED;
    c->signals_valid = 0;
    c->start_time = 0.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ values */
static int ensure_signals(Fmi2Instance *c) {
    if (c->signals_valid) return 0;
    if (brc_signals(c->e)) return -1;
    c->signals_valid = 1;
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    BrcEngine *e = c->e;
    int derivs_done = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi2GetReal");
        if (!v) return fmi2Error;
        switch (v->kind) {
        case BRC_VAR_TIME: value[i] = e->t; break;
        case BRC_VAR_INPUT: value[i] = e->ext[v->index] + (e->t - e->ext_time) * e->ext_rate[v->index]; break;
        case BRC_VAR_PARAMETER: value[i] = e->p[v->index]; break;
        case BRC_VAR_STATE: value[i] = e->xc[v->index]; break;
        case BRC_VAR_OUTPUT:
            if (ensure_signals(c)) return engine_error(c, "fmi2GetReal");
            value[i] = e->sig[v->index];
            break;
        case BRC_VAR_DERIVATIVE:
            if (!derivs_done) {
                if (brc_derivatives(e)) return engine_error(c, "fmi2GetReal");
                derivs_done = 1;
            }
            value[i] = e->xdot[v->index];
            break;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    BrcEngine *e = c->e;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi2SetReal");
        if (!v) return fmi2Error;
        switch (v->kind) {
        case BRC_VAR_INPUT: brc_set_input(e, v->index, value[i]); break;
        case BRC_VAR_PARAMETER: e->p[v->index] = value[i]; break;
        case BRC_VAR_STATE:
            if (c->state != ST_INSTANTIATED && c->state != ST_INITIALIZATION) {
                log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: a state can only be set before initialization"
                        " (use fmi2SetContinuousStates)");
                return fmi2Error;
            }
            e->xc[v->index] = value[i];
            break;
        default:
            log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u is not settable", (unsigned)vr[i]);
            return fmi2Error;
        }
    }
    c->signals_valid = 0;
    return fmi2OK;
}

static fmi2Status no_such_variables(fmi2Component comp, size_t nvr, const char *function) {
    if (nvr == 0) return fmi2OK;
    log_msg((Fmi2Instance *)comp, fmi2Error, "logStatusError", "%s: the model has no such variables", function);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2GetInteger");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2GetBoolean");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2GetString");
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2SetInteger");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2SetBoolean");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2SetString");
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (*state) {
        if (brc_copy_state((BrcEngine *)*state, c->e)) return engine_error(c, "fmi2GetFMUstate");
        return fmi2OK;
    }
    BrcEngine *copy = brc_clone(c->e);
    if (!copy) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (!state || brc_copy_state(c->e, (const BrcEngine *)state)) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2SetFMUstate: invalid state");
        return fmi2Error;
    }
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    (void)comp;
    if (state && *state) {
        brc_free((BrcEngine *)*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)comp;
    *size = sizeof(double) * brc_serialized_size((const BrcEngine *)state);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    const BrcEngine *s = (const BrcEngine *)state;
    if (size < sizeof(double) * brc_serialized_size(s)) {
        log_msg((Fmi2Instance *)comp, fmi2Error, "logStatusError", "fmi2SerializeFMUstate: buffer too small");
        return fmi2Error;
    }
    double *buf = (double *)malloc(sizeof(double) * brc_serialized_size(s));
    if (!buf) return fmi2Error;
    brc_serialize(s, buf);
    memcpy(serialized, buf, sizeof(double) * brc_serialized_size(s));
    free(buf);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    BrcEngine *s = brc_new(&brc_model);
    size_t n = size / sizeof(double);
    double *buf = (double *)malloc(size > 0 ? size : 1);
    if (!s || !buf) {
        brc_free(s);
        free(buf);
        return fmi2Error;
    }
    memcpy(buf, serialized, size);
    int rc = brc_deserialize(s, buf, n);
    free(buf);
    if (rc) {
        brc_free(s);
        log_msg(c, fmi2Error, "logStatusError", "fmi2DeSerializeFMUstate: not a state of this FMU");
        return fmi2Error;
    }
    if (*state) brc_free((BrcEngine *)*state);
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    log_msg((Fmi2Instance *)comp, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative is not provided");
    return fmi2Error;
}

/* ------------------------------------------------------------------ model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_process_due_events(c->e)) return engine_error(c, "fmi2NewDiscreteStates");
    c->signals_valid = 0;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    double next;
    info->nextEventTimeDefined = brc_next_event_time(c->e, &next) ? fmi2True : fmi2False;
    info->nextEventTime = info->nextEventTimeDefined ? next : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    c->e->t = time;
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (nx != (size_t)brc_model.n_xc) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2SetContinuousStates: expected %d states, got %zu",
                brc_model.n_xc, nx);
        return fmi2Error;
    }
    memcpy(c->e->xc, x, sizeof(double) * nx);
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (nx != (size_t)brc_model.n_xc) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2GetDerivatives: expected %d states, got %zu", brc_model.n_xc, nx);
        return fmi2Error;
    }
    if (brc_derivatives(c->e)) return engine_error(c, "fmi2GetDerivatives");
    memcpy(derivatives, c->e->xdot, sizeof(double) * nx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real eventIndicators[], size_t ni) {
    (void)comp;
    (void)eventIndicators;
    return ni == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (nx != (size_t)brc_model.n_xc) return fmi2Error;
    memcpy(x, c->e->xc, sizeof(double) * nx);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[], size_t nx) {
    (void)comp;
    for (size_t i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi2SetRealInputDerivatives");
        if (!v) return fmi2Error;
        if (v->kind != BRC_VAR_INPUT || order[i] != 1) {
            log_msg(c, fmi2Error, "logStatusError",
                    "fmi2SetRealInputDerivatives: only first derivatives of inputs (vr %u, order %d)",
                    (unsigned)vr[i], (int)order[i]);
            return fmi2Error;
        }
        brc_set_input_rate(c->e, v->index, value[i]);
    }
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    double *rates = (double *)malloc(sizeof(double) * (brc_model.n_sig + 1));
    if (!rates) return fmi2Error;
    if (brc_signal_rates(c->e, rates)) {
        free(rates);
        return engine_error(c, "fmi2GetRealOutputDerivatives");
    }
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi2GetRealOutputDerivatives");
        if (!v || v->kind != BRC_VAR_OUTPUT || order[i] != 1) {
            free(rates);
            log_msg(c, fmi2Error, "logStatusError", "fmi2GetRealOutputDerivatives: only first derivatives of outputs");
            return fmi2Error;
        }
        value[i] = rates[v->index];
    }
    free(rates);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (c->state != ST_RUNNING) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2DoStep: the FMU is not initialized");
        return fmi2Error;
    }
    if (communicationStepSize < 0) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2DoStep: negative step size %g", communicationStepSize);
        return fmi2Error;
    }
    double stop = brc_snap_to_tick(c->e, currentCommunicationPoint + communicationStepSize);
    if (brc_advance(c->e, stop)) return engine_error(c, "fmi2DoStep");
    if (brc_model.eager_events && brc_process_due_events(c->e)) return engine_error(c, "fmi2DoStep");
    c->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    (void)comp;
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)comp; (void)s;
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (s == fmi2LastSuccessfulTime) {
        *value = c->e->t;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)comp;
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}
