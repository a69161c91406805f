/* fmi3_functions.c -- the FMI 3.0 API of every blockrc FMU (ME and CS), shared by all
 * exports. The model itself is the generated `brc_model` (brc_model.h); its run-time
 * is brc_engine.c, its variables brc_access.c. Compiled only as part of fmu.c (on its
 * own this file is empty); the FMI functions are its only external symbols.
 *
 * Supported: Model Exchange (derivatives, outputs, time events at sample ticks,
 * event iteration), Co-Simulation (embedded solver, doStep landing on sample ticks,
 * output derivatives of order 1 when exported with them), array variables,
 * directional and adjoint derivatives, get/set/serialize FMU state (also into a
 * fresh instance). Not supported: scheduled execution, clocks, event mode in
 * co-simulation, early return, variable types other than Float64.
 */
#ifdef BRC_UNITY_BUILD
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "brc_access.h"
#include "brc_engine.h"

#define CO_SIMULATION(c) ((c)->cosim)

typedef struct {
    BrcEngine *e;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    char name[128];
    int cosim;
    int log_events;            /* category logEvents enabled (debug logging on) */
} Fmi3Inst;

static const char *const LOG_CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusError"};

/* Errors and warnings always reach the logger; events only with debug logging on. */
static void log_msg(Fmi3Inst *c, fmi3Status status, const char *category, const char *fmt, ...) {
    if (!c->logger) return;
    if (status == fmi3OK && !c->log_events) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->logger(c->env, status, category, buf);
}

/* A refused call (the message of the engine or of the variable access). */
static fmi3Status report_failure(Fmi3Inst *c, const char *function) {
    if (strstr(c->e->message, "(t = ")) log_msg(c, fmi3Error, "logStatusError", "%s: %s", function, c->e->message);
    else log_msg(c, fmi3Error, "logStatusError", "%s: %s (t = %.17g s)", function, c->e->message, c->e->t);
    return fmi3Error;
}

/* A failure of the run itself: the instance can only be reset, restored or freed. */
static fmi3Status engine_error(Fmi3Inst *c, const char *function) {
    log_msg(c, fmi3Error, "logStatusError", "%s: %s", function, c->e->message);
    c->e->phase = BRC_PHASE_ERROR;
    return fmi3Error;
}

static fmi3Status refuse(Fmi3Inst *c, const char *function, const char *what) {
    log_msg(c, fmi3Error, "logStatusError", "%s: %s", function, what);
    return fmi3Error;
}

static fmi3Status unsupported(fmi3Instance inst, const char *function) {
    return refuse((Fmi3Inst *)inst, function, "not supported by this FMU");
}

/* ------------------------------------------------------------------ life cycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn, size_t n, const fmi3String categories[]) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    int events = 0;
    for (size_t i = 0; i < n; i++) {
        int known = 0;
        for (size_t k = 0; k < sizeof(LOG_CATEGORIES) / sizeof(LOG_CATEGORIES[0]); k++)
            if (categories[i] && strcmp(categories[i], LOG_CATEGORIES[k]) == 0) known = 1;
        if (!known) {
            log_msg(c, fmi3Error, "logStatusError", "fmi3SetDebugLogging: unknown log category %s (known: "
                    "logEvents, logStatusWarning, logStatusError)", categories[i] ? categories[i] : "(null)");
            return fmi3Error;
        }
        if (strcmp(categories[i], "logEvents") == 0) events = 1;
    }
    c->log_events = loggingOn && (n == 0 || events);
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logger, int cosim) {
    if (!token || strcmp(token, brc_model.token) != 0) {
        if (logger) logger(env, fmi3Error, "logStatusError", "fmi3Instantiate: wrong instantiation token");
        return NULL;
    }
    if (!(brc_model.interfaces & (cosim ? BRC_CO_SIMULATION : BRC_MODEL_EXCHANGE))) {
        if (logger)
            logger(env, fmi3Error, "logStatusError", cosim ? "fmi3InstantiateCoSimulation: this FMU provides no "
                   "Co-Simulation interface" : "fmi3InstantiateModelExchange: this FMU provides no Model Exchange "
                   "interface");
        return NULL;
    }
    Fmi3Inst *c = (Fmi3Inst *)calloc(1, sizeof(Fmi3Inst));
    if (!c) return NULL;
    c->e = brc_new(&brc_model);
    if (!c->e) {
        free(c);
        return NULL;
    }
    c->env = env;
    c->logger = logger;
    snprintf(c->name, sizeof(c->name), "%s", name ? name : brc_model.identifier);
    c->cosim = cosim;
    c->log_events = loggingOn;
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, 0);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)");
        return NULL;
    }
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, 1);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "scheduled execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance inst) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (!c) return;
    brc_free(c->e);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    (void)stopTimeDefined;
    (void)stopTime;
    c->e->start_time = startTime;
    brc_set_time(c->e, startTime);
    if (toleranceDefined && tolerance > 0) {
        c->e->rtol = tolerance;
        c->e->atol = tolerance * 1e-2;
    }
    c->e->phase = BRC_PHASE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_start(c->e)) return engine_error(c, "fmi3ExitInitializationMode");
    if (CO_SIMULATION(c) && brc_model.eager_events && brc_process_due_events(c->e))
        return engine_error(c, "fmi3ExitInitializationMode");
    c->e->phase = BRC_PHASE_RUNNING;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance inst) {
    (void)inst;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance inst) {
    ((Fmi3Inst *)inst)->e->phase = BRC_PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance inst) {
    brc_reset(((Fmi3Inst *)inst)->e);
    return fmi3OK;
}

/* ------------------------------------------------------------------ values */
fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_get_real(c->e, vr, nvr, values, nValues)) return report_failure(c, "fmi3GetFloat64");
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_set_real(c->e, vr, nvr, values, nValues)) return report_failure(c, "fmi3SetFloat64");
    return fmi3OK;
}

static fmi3Status no_vars(fmi3Instance inst, size_t nvr, const char *function) {
    if (nvr == 0) return fmi3OK;
    return refuse((Fmi3Inst *)inst, function, "the model has no such variables");
}

#define BRC_NO_GET(NAME, T)                                                                                      \
    fmi3Status NAME(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nValues) { \
        (void)vr; (void)values; (void)nValues;                                                                 \
        return no_vars(inst, nvr, #NAME);                                                                      \
    }
#define BRC_NO_SET(NAME, T)                                                                                            \
    fmi3Status NAME(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const T values[], size_t nValues) { \
        (void)vr; (void)values; (void)nValues;                                                                       \
        return no_vars(inst, nvr, #NAME);                                                                            \
    }
BRC_NO_GET(fmi3GetFloat32, fmi3Float32)
BRC_NO_GET(fmi3GetInt8, fmi3Int8)
BRC_NO_GET(fmi3GetUInt8, fmi3UInt8)
BRC_NO_GET(fmi3GetInt16, fmi3Int16)
BRC_NO_GET(fmi3GetUInt16, fmi3UInt16)
BRC_NO_GET(fmi3GetInt32, fmi3Int32)
BRC_NO_GET(fmi3GetUInt32, fmi3UInt32)
BRC_NO_GET(fmi3GetInt64, fmi3Int64)
BRC_NO_GET(fmi3GetUInt64, fmi3UInt64)
BRC_NO_GET(fmi3GetBoolean, fmi3Boolean)
BRC_NO_GET(fmi3GetString, fmi3String)
BRC_NO_SET(fmi3SetFloat32, fmi3Float32)
BRC_NO_SET(fmi3SetInt8, fmi3Int8)
BRC_NO_SET(fmi3SetUInt8, fmi3UInt8)
BRC_NO_SET(fmi3SetInt16, fmi3Int16)
BRC_NO_SET(fmi3SetUInt16, fmi3UInt16)
BRC_NO_SET(fmi3SetInt32, fmi3Int32)
BRC_NO_SET(fmi3SetUInt32, fmi3UInt32)
BRC_NO_SET(fmi3SetInt64, fmi3Int64)
BRC_NO_SET(fmi3SetUInt64, fmi3UInt64)
BRC_NO_SET(fmi3SetBoolean, fmi3Boolean)
BRC_NO_SET(fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return no_vars(inst, nvr, "fmi3GetBinary");
}
fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return no_vars(inst, nvr, "fmi3SetBinary");
}
fmi3Status fmi3GetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_vars(inst, nvr, "fmi3GetClock");
}
fmi3Status fmi3SetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_vars(inst, nvr, "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance inst, fmi3ValueReference vr, size_t *n) {
    (void)vr; (void)n;
    return unsupported(inst, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance inst, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return unsupported(inst, "fmi3GetVariableDependencies");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState *state) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (*state) {
        if (brc_copy_state((BrcEngine *)*state, c->e)) return refuse(c, "fmi3GetFMUState", "out of memory");
        return fmi3OK;
    }
    BrcEngine *copy = brc_clone(c->e);
    if (!copy) return refuse(c, "fmi3GetFMUState", "out of memory");
    *state = copy;
    return fmi3OK;
}

/* Also into an instance that was never initialised: the state carries the phase. */
fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState state) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (!state || brc_copy_state(c->e, (const BrcEngine *)state))
        return refuse(c, "fmi3SetFMUState", "not a state of this FMU");
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState *state) {
    (void)inst;
    if (state && *state) {
        brc_free((BrcEngine *)*state);
        *state = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState state, size_t *size) {
    (void)inst;
    *size = sizeof(double) * brc_serialized_size((const BrcEngine *)state);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState state, fmi3Byte serialized[], size_t size) {
    const BrcEngine *s = (const BrcEngine *)state;
    size_t n = brc_serialized_size(s);
    if (size < sizeof(double) * n) return refuse((Fmi3Inst *)inst, "fmi3SerializeFMUState", "buffer too small");
    double *buf = (double *)malloc(sizeof(double) * n);
    if (!buf) return refuse((Fmi3Inst *)inst, "fmi3SerializeFMUState", "out of memory");
    brc_serialize(s, buf);
    memcpy(serialized, buf, sizeof(double) * n);
    free(buf);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte serialized[], size_t size, fmi3FMUState *state) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    BrcEngine *s = brc_new(&brc_model);
    double *buf = (double *)malloc(size > 0 ? size : 1);
    if (!s || !buf) {
        brc_free(s);
        free(buf);
        return refuse(c, "fmi3DeserializeFMUState", "out of memory");
    }
    memcpy(buf, serialized, size);
    int rc = brc_deserialize(s, buf, size / sizeof(double));
    free(buf);
    if (rc) {
        brc_free(s);
        return refuse(c, "fmi3DeserializeFMUState", "not a serialized state of this FMU");
    }
    if (*state) brc_free((BrcEngine *)*state);
    *state = s;
    return fmi3OK;
}

/* ------------------------------------------------------------------ derivatives */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_directional_derivative(c->e, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                                   nSensitivity))
        return report_failure(c, "fmi3GetDirectionalDerivative");
    return fmi3OK;
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_adjoint_derivative(c->e, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity))
        return report_failure(c, "fmi3GetAdjointDerivative");
    return fmi3OK;
}

/* ------------------------------------------------------------------ not provided */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance inst) { return unsupported(inst, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance inst) { return unsupported(inst, "fmi3ExitConfigurationMode"); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return unsupported(inst, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(inst, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(inst, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(inst, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    return unsupported(inst, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(inst, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(inst, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(inst, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance inst) { return unsupported(inst, "fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3ActivateModelPartition(fmi3Instance inst, fmi3ValueReference clockReference, fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(inst, "fmi3ActivateModelPartition");
}

/* ------------------------------------------------------------------ model exchange */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    BrcEventInfo ev;
    if (brc_event_update(c->e, &ev)) return engine_error(c, "fmi3UpdateDiscreteStates");
    if (ev.ticks)
        log_msg(c, fmi3OK, "logEvents", "fmi3UpdateDiscreteStates: sample tick at t = %.17g s%s", c->e->t,
                ev.values_changed ? ", the state derivative jumps" : "");
    *discreteStatesNeedUpdate = ev.discrete_states_need_update ? fmi3True : fmi3False;
    *terminateSimulation = ev.terminate ? fmi3True : fmi3False;
    *nominalsOfContinuousStatesChanged = ev.nominals_changed ? fmi3True : fmi3False;
    *valuesOfContinuousStatesChanged = ev.values_changed ? fmi3True : fmi3False;
    *nextEventTimeDefined = ev.next_time_defined ? fmi3True : fmi3False;
    *nextEventTime = ev.next_time_defined ? ev.next_time : 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst) {
    (void)inst;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance inst, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    double tick;
    if (brc_missed_event(c->e, &tick)) {
        log_msg(c, fmi3Warning, "logStatusWarning", "fmi3CompletedIntegratorStep: the integrator stepped to "
                "t = %.17g s over the time event at %.17g s (nextEventTime)", c->e->t, tick);
        return fmi3Warning;
    }
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance inst, fmi3Float64 time) {
    brc_set_time(((Fmi3Inst *)inst)->e, time);
    return fmi3OK;
}

static fmi3Status check_states(Fmi3Inst *c, size_t nx, const char *function) {
    if (nx == (size_t)brc_model.n_xc) return fmi3OK;
    log_msg(c, fmi3Error, "logStatusError", "%s: expected %d states, got %zu", function, brc_model.n_xc, nx);
    return fmi3Error;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance inst, const fmi3Float64 x[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (check_states(c, nx, "fmi3SetContinuousStates")) return fmi3Error;
    brc_set_states(c->e, x);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance inst, fmi3Float64 derivatives[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (check_states(c, nx, "fmi3GetContinuousStateDerivatives")) return fmi3Error;
    if (brc_derivatives(c->e)) return engine_error(c, "fmi3GetContinuousStateDerivatives");
    memcpy(derivatives, c->e->xdot, sizeof(double) * nx);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance inst, fmi3Float64 eventIndicators[], size_t ni) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_event_indicators(c->e, eventIndicators, ni)) return report_failure(c, "fmi3GetEventIndicators");
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance inst, fmi3Float64 x[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (check_states(c, nx, "fmi3GetContinuousStates")) return fmi3Error;
    memcpy(x, c->e->xc, sizeof(double) * nx);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance inst, fmi3Float64 nominals[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (check_states(c, nx, "fmi3GetNominalsOfContinuousStates")) return fmi3Error;
    if (nx) memcpy(nominals, brc_model.xc_nominal, sizeof(double) * nx);
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance inst, size_t *n) {
    (void)inst;
    *n = (size_t)brc_model.n_indicators;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance inst, size_t *n) {
    (void)inst;
    *n = (size_t)brc_model.n_xc;
    return fmi3OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance inst) {
    (void)inst;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    long count = brc_value_count(c->e, vr, nvr);
    if (count < 0 || (size_t)count != nValues) return refuse(c, "fmi3GetOutputDerivatives", "wrong number of values");
    double *rates = (double *)malloc(sizeof(double) * (brc_model.n_sig + 1));
    if (!rates) return refuse(c, "fmi3GetOutputDerivatives", "out of memory");
    if (brc_signal_rates(c->e, rates)) {
        free(rates);
        return report_failure(c, "fmi3GetOutputDerivatives");
    }
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = &brc_model.vars[vr[i]];
        if (v->kind != BRC_VAR_OUTPUT || orders[i] != 1) {
            free(rates);
            return refuse(c, "fmi3GetOutputDerivatives", "only first derivatives of outputs");
        }
        for (int j = 0; j < v->count; j++) values[k++] = rates[v->index[j]];
    }
    free(rates);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    BrcEngine *e = c->e;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = e->t;
    if (e->phase != BRC_PHASE_RUNNING) return refuse(c, "fmi3DoStep", "the FMU is not initialized");
    if (communicationStepSize < 0) {
        log_msg(c, fmi3Error, "logStatusError", "fmi3DoStep: negative step size %g", communicationStepSize);
        return fmi3Error;
    }
    fmi3Status status = fmi3OK;
    if (fabs(currentCommunicationPoint - e->t) > 1e-9 * fmax(1.0, fabs(e->t))) {
        log_msg(c, fmi3Warning, "logStatusWarning", "fmi3DoStep: currentCommunicationPoint %.17g s is not the "
                "FMU's time %.17g s; stepping from the FMU's time", currentCommunicationPoint, e->t);
        status = fmi3Warning;
    }
    double stop = brc_snap_to_tick(e, currentCommunicationPoint + communicationStepSize);
    int rc = brc_advance(e, stop);
    if (!rc && brc_model.eager_events) rc = brc_process_due_events(e);
    *lastSuccessfulTime = e->t;
    if (rc) return engine_error(c, "fmi3DoStep");
    return status;
}

#endif /* BRC_UNITY_BUILD */
