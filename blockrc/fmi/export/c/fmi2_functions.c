/* fmi2_functions.c -- the FMI 2.0 API of every blockrc FMU (ME and CS), shared by all
 * exports. The model itself is the generated `brc_model` (brc_model.h); its run-time
 * is brc_engine.c, its variables brc_access.c. Compiled only as part of fmu.c (on its
 * own this file is empty); the FMI functions are its only external symbols.
 *
 * Supported: Model Exchange (derivatives, outputs, time events at sample ticks,
 * event iteration), Co-Simulation (embedded solver, doStep landing on sample ticks,
 * input derivatives of order 1, output derivatives of order 1 when exported with
 * them), directional derivatives, get/set/serialize FMU state (also into a fresh
 * instance). Not supported: asynchronous steps, integer/boolean/string variables
 * (the model has none).
 */
#ifdef BRC_UNITY_BUILD
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "brc_access.h"
#include "brc_engine.h"

/* Some copies of fmi2Functions.h (FMPy's) ignore FMI2_FUNCTION_PREFIX; the standard's
   does what this does. The function definitions below then carry the prefix. */
#ifdef FMI2_FUNCTION_PREFIX
#undef fmi2FullName
#define brc_fmi2_paste(a, b) a##b
#define brc_fmi2_paste_b(a, b) brc_fmi2_paste(a, b)
#define fmi2FullName(name) brc_fmi2_paste_b(FMI2_FUNCTION_PREFIX, name)
#endif

#define CO_SIMULATION(c) ((c)->type == fmi2CoSimulation)

typedef struct {
    BrcEngine *e;
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Type type;
    int log_events;            /* category logEvents enabled (debug logging on) */
} Fmi2Instance;

static const char *const LOG_CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusError"};

/* Errors and warnings always reach the logger; events only with debug logging on. */
static void log_msg(Fmi2Instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    if (!c->cb.logger) return;
    if (status == fmi2OK && !c->log_events) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", buf);
}

/* A refused call (the message of the engine or of the variable access). */
static fmi2Status report_failure(Fmi2Instance *c, const char *function) {
    if (strstr(c->e->message, "(t = ")) log_msg(c, fmi2Error, "logStatusError", "%s: %s", function, c->e->message);
    else log_msg(c, fmi2Error, "logStatusError", "%s: %s (t = %.17g s)", function, c->e->message, c->e->t);
    return fmi2Error;
}

/* A failure of the run itself: the instance can only be reset, restored or freed. */
static fmi2Status engine_error(Fmi2Instance *c, const char *function) {
    log_msg(c, fmi2Error, "logStatusError", "%s: %s", function, c->e->message);
    c->e->phase = BRC_PHASE_ERROR;
    return fmi2Error;
}

static fmi2Status refuse(Fmi2Instance *c, const char *function, const char *what) {
    log_msg(c, fmi2Error, "logStatusError", "%s: %s", function, what);
    return fmi2Error;
}

/* ------------------------------------------------------------------ common */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    int events = 0;
    for (size_t i = 0; i < n; i++) {
        int known = 0;
        for (size_t k = 0; k < sizeof(LOG_CATEGORIES) / sizeof(LOG_CATEGORIES[0]); k++)
            if (categories[i] && strcmp(categories[i], LOG_CATEGORIES[k]) == 0) known = 1;
        if (!known) {
            log_msg(c, fmi2Error, "logStatusError", "fmi2SetDebugLogging: unknown log category %s (known: "
                    "logEvents, logStatusWarning, logStatusError)", categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
        if (strcmp(categories[i], "logEvents") == 0) events = 1;
    }
    c->log_events = loggingOn && (n == 0 || events);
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
    int wanted = fmuType == fmi2CoSimulation ? BRC_CO_SIMULATION : BRC_MODEL_EXCHANGE;
    if (!(brc_model.interfaces & wanted)) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: this FMU provides no %s interface",
                          fmuType == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange");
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
    c->log_events = loggingOn;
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
    c->e->start_time = startTime;
    brc_set_time(c->e, startTime);
    if (toleranceDefined && tolerance > 0) {
        c->e->rtol = tolerance;
        c->e->atol = tolerance * 1e-2;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    c->e->phase = BRC_PHASE_INITIALIZATION;
    c->e->signals_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_start(c->e)) return engine_error(c, "fmi2ExitInitializationMode");
    if (CO_SIMULATION(c) && brc_model.eager_events && brc_process_due_events(c->e))
        return engine_error(c, "fmi2ExitInitializationMode");
    c->e->phase = BRC_PHASE_RUNNING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    ((Fmi2Instance *)comp)->e->phase = BRC_PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    brc_reset(((Fmi2Instance *)comp)->e);
    return fmi2OK;
}

/* ------------------------------------------------------------------ values */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_get_real(c->e, vr, nvr, value, nvr)) return report_failure(c, "fmi2GetReal");
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_set_real(c->e, vr, nvr, value, nvr)) return report_failure(c, "fmi2SetReal");
    return fmi2OK;
}

static fmi2Status no_such_variables(fmi2Component comp, size_t nvr, const char *function) {
    if (nvr == 0) return fmi2OK;
    return refuse((Fmi2Instance *)comp, function, "the model has no such variables");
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
        if (brc_copy_state((BrcEngine *)*state, c->e)) return refuse(c, "fmi2GetFMUstate", "out of memory");
        return fmi2OK;
    }
    BrcEngine *copy = brc_clone(c->e);
    if (!copy) return refuse(c, "fmi2GetFMUstate", "out of memory");
    *state = copy;
    return fmi2OK;
}

/* Also into an instance that was never initialised: the state carries the phase. */
fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (!state || brc_copy_state(c->e, (const BrcEngine *)state))
        return refuse(c, "fmi2SetFMUstate", "not a state of this FMU");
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
    size_t n = brc_serialized_size(s);
    if (size < sizeof(double) * n) return refuse((Fmi2Instance *)comp, "fmi2SerializeFMUstate", "buffer too small");
    double *buf = (double *)malloc(sizeof(double) * n);
    if (!buf) return refuse((Fmi2Instance *)comp, "fmi2SerializeFMUstate", "out of memory");
    brc_serialize(s, buf);
    memcpy(serialized, buf, sizeof(double) * n);
    free(buf);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    BrcEngine *s = brc_new(&brc_model);
    double *buf = (double *)malloc(size > 0 ? size : 1);
    if (!s || !buf) {
        brc_free(s);
        free(buf);
        return refuse(c, "fmi2DeSerializeFMUstate", "out of memory");
    }
    memcpy(buf, serialized, size);
    int rc = brc_deserialize(s, buf, size / sizeof(double));
    free(buf);
    if (rc) {
        brc_free(s);
        return refuse(c, "fmi2DeSerializeFMUstate", "not a serialized state of this FMU");
    }
    if (*state) brc_free((BrcEngine *)*state);
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_directional_derivative(c->e, vUnknown, nUnknown, vKnown, nKnown, dvKnown, nKnown, dvUnknown, nUnknown))
        return report_failure(c, "fmi2GetDirectionalDerivative");
    return fmi2OK;
}

/* ------------------------------------------------------------------ model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    BrcEventInfo ev;
    if (brc_event_update(c->e, &ev)) return engine_error(c, "fmi2NewDiscreteStates");
    if (ev.ticks)
        log_msg(c, fmi2OK, "logEvents", "fmi2NewDiscreteStates: sample tick at t = %.17g s%s", c->e->t,
                ev.values_changed ? ", the state derivative jumps" : "");
    info->newDiscreteStatesNeeded = ev.discrete_states_need_update ? fmi2True : fmi2False;
    info->terminateSimulation = ev.terminate ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = ev.nominals_changed ? fmi2True : fmi2False;
    info->valuesOfContinuousStatesChanged = ev.values_changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = ev.next_time_defined ? fmi2True : fmi2False;
    info->nextEventTime = ev.next_time_defined ? ev.next_time : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    double tick;
    if (brc_missed_event(c->e, &tick)) {
        log_msg(c, fmi2Warning, "logStatusWarning", "fmi2CompletedIntegratorStep: the integrator stepped to "
                "t = %.17g s over the time event at %.17g s (nextEventTime)", c->e->t, tick);
        return fmi2Warning;
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    brc_set_time(((Fmi2Instance *)comp)->e, time);
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (nx != (size_t)brc_model.n_xc) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2SetContinuousStates: expected %d states, got %zu",
                brc_model.n_xc, nx);
        return fmi2Error;
    }
    brc_set_states(c->e, x);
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
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (brc_event_indicators(c->e, eventIndicators, ni)) return report_failure(c, "fmi2GetEventIndicators");
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (nx != (size_t)brc_model.n_xc) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2GetContinuousStates: expected %d states, got %zu",
                brc_model.n_xc, nx);
        return fmi2Error;
    }
    memcpy(x, c->e->xc, sizeof(double) * nx);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[], size_t nx) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    if (nx != (size_t)brc_model.n_xc) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2GetNominalsOfContinuousStates: expected %d states, got %zu",
                brc_model.n_xc, nx);
        return fmi2Error;
    }
    if (nx) memcpy(x_nominal, brc_model.xc_nominal, sizeof(double) * nx);
    return fmi2OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)brc_model.n_vars || brc_model.vars[vr[i]].kind != BRC_VAR_INPUT ||
            order[i] != 1) {
            log_msg(c, fmi2Error, "logStatusError",
                    "fmi2SetRealInputDerivatives: only first derivatives of inputs (vr %u, order %d)",
                    (unsigned)vr[i], (int)order[i]);
            return fmi2Error;
        }
        brc_set_input_rate(c->e, brc_model.vars[vr[i]].index[0], value[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    double *rates = (double *)malloc(sizeof(double) * (brc_model.n_sig + 1));
    if (!rates) return refuse(c, "fmi2GetRealOutputDerivatives", "out of memory");
    if (brc_signal_rates(c->e, rates)) {
        free(rates);
        return report_failure(c, "fmi2GetRealOutputDerivatives");
    }
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)brc_model.n_vars || brc_model.vars[vr[i]].kind != BRC_VAR_OUTPUT ||
            order[i] != 1) {
            free(rates);
            return refuse(c, "fmi2GetRealOutputDerivatives", "only first derivatives of outputs");
        }
        value[i] = rates[brc_model.vars[vr[i]].index[0]];
    }
    free(rates);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    Fmi2Instance *c = (Fmi2Instance *)comp;
    BrcEngine *e = c->e;
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (e->phase != BRC_PHASE_RUNNING) return refuse(c, "fmi2DoStep", "the FMU is not initialized");
    if (communicationStepSize < 0) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2DoStep: negative step size %g", communicationStepSize);
        return fmi2Error;
    }
    fmi2Status status = fmi2OK;
    if (fabs(currentCommunicationPoint - e->t) > 1e-9 * fmax(1.0, fabs(e->t))) {
        log_msg(c, fmi2Warning, "logStatusWarning", "fmi2DoStep: currentCommunicationPoint %.17g s is not the "
                "FMU's time %.17g s; stepping from the FMU's time", currentCommunicationPoint, e->t);
        status = fmi2Warning;
    }
    double stop = brc_snap_to_tick(e, currentCommunicationPoint + communicationStepSize);
    if (brc_advance(e, stop)) return engine_error(c, "fmi2DoStep");
    if (brc_model.eager_events && brc_process_due_events(e)) return engine_error(c, "fmi2DoStep");
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return refuse((Fmi2Instance *)comp, "fmi2CancelStep", "steps are never asynchronous");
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

#endif /* BRC_UNITY_BUILD */
