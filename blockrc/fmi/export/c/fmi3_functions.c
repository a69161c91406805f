/* fmi3_functions.c -- the FMI 3.0 API of every blockrc FMU (ME and CS), shared by all
 * exports. The model itself is the generated `brc_model` (brc_model.h); its run-time
 * is brc_engine.c.
 *
 * Supported: Model Exchange (derivatives, outputs, time events at sample ticks),
 * Co-Simulation (embedded solver, doStep landing on sample ticks, output
 * derivatives of order 1 when exported with them), get/set/serialize FMU state.
 * Not supported: scheduled execution, clocks, event mode in co-simulation, early
 * return, directional/adjoint derivatives, variable types other than Float64.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "brc_engine.h"

#define CO_SIMULATION(c) ((c)->cosim)

typedef enum { ST_INSTANTIATED, ST_INITIALIZATION, ST_RUNNING, ST_TERMINATED, ST_ERROR } Fmi3State;

typedef struct {
    BrcEngine *e;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    char name[128];
    int cosim;
    int logging;
    Fmi3State state;
    double start_time;
    int signals_valid;
} Fmi3Inst;

static void log_msg(Fmi3Inst *c, fmi3Status status, const char *category, const char *fmt, ...) {
    if (!c->logger) return;
    if (status == fmi3OK && !c->logging) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->logger(c->env, status, category, buf);
}

static fmi3Status engine_error(Fmi3Inst *c, const char *function) {
    log_msg(c, fmi3Error, "logStatusError", "%s: %s", function, c->e->message);
    c->state = ST_ERROR;
    return fmi3Error;
}

static const BrcVariable *variable(Fmi3Inst *c, fmi3ValueReference vr, const char *function) {
    if (vr >= (fmi3ValueReference)brc_model.n_vars) {
        log_msg(c, fmi3Error, "logStatusError", "%s: unknown value reference %u", function, (unsigned)vr);
        return NULL;
    }
    return &brc_model.vars[vr];
}

static fmi3Status unsupported(fmi3Instance inst, const char *function) {
    log_msg((Fmi3Inst *)inst, fmi3Error, "logStatusError", "%s is not supported by this FMU", function);
    return fmi3Error;
}

/* ------------------------------------------------------------------ life cycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn, size_t n, const fmi3String categories[]) {
    (void)n;
    (void)categories;
    ((Fmi3Inst *)inst)->logging = loggingOn;
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logger, int cosim) {
    if (!token || strcmp(token, brc_model.token) != 0) {
        if (logger) logger(env, fmi3Error, "logStatusError", "fmi3Instantiate: wrong instantiation token");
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
    c->logging = loggingOn;
    c->state = ST_INSTANTIATED;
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
    c->start_time = startTime;
    c->e->t = startTime;
    if (toleranceDefined && tolerance > 0) {
        c->e->rtol = tolerance;
        c->e->atol = tolerance * 1e-2;
    }
    c->state = ST_INITIALIZATION;
    c->signals_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (brc_start(c->e, c->start_time)) return engine_error(c, "fmi3ExitInitializationMode");
    if (CO_SIMULATION(c) && brc_model.eager_events && brc_process_due_events(c->e))
        return engine_error(c, "fmi3ExitInitializationMode");
    c->state = ST_RUNNING;
    c->signals_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance inst) {
    (void)inst;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance inst) {
    ((Fmi3Inst *)inst)->state = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance inst) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    brc_reset(c->e);
    c->state = ST_INSTANTIATED;
    c->signals_valid = 0;
    c->start_time = 0.0;
    return fmi3OK;
}

/* ------------------------------------------------------------------ values */
static int ensure_signals(Fmi3Inst *c) {
    if (c->signals_valid) return 0;
    if (brc_signals(c->e)) return -1;
    c->signals_valid = 1;
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    BrcEngine *e = c->e;
    int derivs_done = 0;
    if (nValues < nvr) return unsupported(inst, "fmi3GetFloat64 with arrays");
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi3GetFloat64");
        if (!v) return fmi3Error;
        switch (v->kind) {
        case BRC_VAR_TIME: values[i] = e->t; break;
        case BRC_VAR_INPUT: values[i] = e->ext[v->index] + (e->t - e->ext_time) * e->ext_rate[v->index]; break;
        case BRC_VAR_PARAMETER: values[i] = e->p[v->index]; break;
        case BRC_VAR_STATE: values[i] = e->xc[v->index]; break;
        case BRC_VAR_OUTPUT:
            if (ensure_signals(c)) return engine_error(c, "fmi3GetFloat64");
            values[i] = e->sig[v->index];
            break;
        case BRC_VAR_DERIVATIVE:
            if (!derivs_done) {
                if (brc_derivatives(e)) return engine_error(c, "fmi3GetFloat64");
                derivs_done = 1;
            }
            values[i] = e->xdot[v->index];
            break;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    BrcEngine *e = c->e;
    if (nValues < nvr) return unsupported(inst, "fmi3SetFloat64 with arrays");
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi3SetFloat64");
        if (!v) return fmi3Error;
        switch (v->kind) {
        case BRC_VAR_INPUT: brc_set_input(e, v->index, values[i]); break;
        case BRC_VAR_PARAMETER: e->p[v->index] = values[i]; break;
        case BRC_VAR_STATE:
            if (c->state != ST_INSTANTIATED && c->state != ST_INITIALIZATION) {
                log_msg(c, fmi3Error, "logStatusError",
                        "fmi3SetFloat64: a state can only be set before initialization (use fmi3SetContinuousStates)");
                return fmi3Error;
            }
            e->xc[v->index] = values[i];
            break;
        default:
            log_msg(c, fmi3Error, "logStatusError", "fmi3SetFloat64: value reference %u is not settable",
                    (unsigned)vr[i]);
            return fmi3Error;
        }
    }
    c->signals_valid = 0;
    return fmi3OK;
}

static fmi3Status no_vars(fmi3Instance inst, size_t nvr, const char *function) {
    if (nvr == 0) return fmi3OK;
    log_msg((Fmi3Inst *)inst, fmi3Error, "logStatusError", "%s: the model has no such variables", function);
    return fmi3Error;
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
        if (brc_copy_state((BrcEngine *)*state, c->e)) return engine_error(c, "fmi3GetFMUState");
        return fmi3OK;
    }
    BrcEngine *copy = brc_clone(c->e);
    if (!copy) {
        log_msg(c, fmi3Error, "logStatusError", "fmi3GetFMUState: out of memory");
        return fmi3Error;
    }
    *state = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState state) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (!state || brc_copy_state(c->e, (const BrcEngine *)state)) {
        log_msg(c, fmi3Error, "logStatusError", "fmi3SetFMUState: invalid state");
        return fmi3Error;
    }
    c->signals_valid = 0;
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
    if (size < sizeof(double) * n) {
        log_msg((Fmi3Inst *)inst, fmi3Error, "logStatusError", "fmi3SerializeFMUState: buffer too small");
        return fmi3Error;
    }
    double *buf = (double *)malloc(sizeof(double) * n);
    if (!buf) return fmi3Error;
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
        return fmi3Error;
    }
    memcpy(buf, serialized, size);
    int rc = brc_deserialize(s, buf, size / sizeof(double));
    free(buf);
    if (rc) {
        brc_free(s);
        log_msg(c, fmi3Error, "logStatusError", "fmi3DeserializeFMUState: not a state of this FMU");
        return fmi3Error;
    }
    if (*state) brc_free((BrcEngine *)*state);
    *state = s;
    return fmi3OK;
}

/* ------------------------------------------------------------------ not provided */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(inst, "fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(inst, "fmi3GetAdjointDerivative");
}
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
    if (brc_process_due_events(c->e)) return engine_error(c, "fmi3UpdateDiscreteStates");
    c->signals_valid = 0;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    double next;
    *nextEventTimeDefined = brc_next_event_time(c->e, &next) ? fmi3True : fmi3False;
    *nextEventTime = *nextEventTimeDefined ? next : 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst) {
    (void)inst;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance inst, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)inst;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance inst, fmi3Float64 time) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    c->e->t = time;
    c->signals_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance inst, const fmi3Float64 x[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (nx != (size_t)brc_model.n_xc) {
        log_msg(c, fmi3Error, "logStatusError", "fmi3SetContinuousStates: expected %d states, got %zu",
                brc_model.n_xc, nx);
        return fmi3Error;
    }
    memcpy(c->e->xc, x, sizeof(double) * nx);
    c->signals_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance inst, fmi3Float64 derivatives[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (nx != (size_t)brc_model.n_xc) return unsupported(inst, "fmi3GetContinuousStateDerivatives with this size");
    if (brc_derivatives(c->e)) return engine_error(c, "fmi3GetContinuousStateDerivatives");
    memcpy(derivatives, c->e->xdot, sizeof(double) * nx);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance inst, fmi3Float64 eventIndicators[], size_t ni) {
    (void)inst;
    (void)eventIndicators;
    return ni == 0 ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance inst, fmi3Float64 x[], size_t nx) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    if (nx != (size_t)brc_model.n_xc) return fmi3Error;
    memcpy(x, c->e->xc, sizeof(double) * nx);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance inst, fmi3Float64 nominals[], size_t nx) {
    (void)inst;
    for (size_t i = 0; i < nx; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance inst, size_t *n) {
    (void)inst;
    *n = 0;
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
    if (nValues < nvr) return unsupported(inst, "fmi3GetOutputDerivatives with arrays");
    double *rates = (double *)malloc(sizeof(double) * (brc_model.n_sig + 1));
    if (!rates) return fmi3Error;
    if (brc_signal_rates(c->e, rates)) {
        free(rates);
        return engine_error(c, "fmi3GetOutputDerivatives");
    }
    for (size_t i = 0; i < nvr; i++) {
        const BrcVariable *v = variable(c, vr[i], "fmi3GetOutputDerivatives");
        if (!v || v->kind != BRC_VAR_OUTPUT || orders[i] != 1) {
            free(rates);
            return unsupported(inst, "fmi3GetOutputDerivatives other than first derivatives of outputs");
        }
        values[i] = rates[v->index];
    }
    free(rates);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Fmi3Inst *c = (Fmi3Inst *)inst;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->e->t;
    if (c->state != ST_RUNNING) {
        log_msg(c, fmi3Error, "logStatusError", "fmi3DoStep: the FMU is not initialized");
        return fmi3Error;
    }
    if (communicationStepSize < 0) {
        log_msg(c, fmi3Error, "logStatusError", "fmi3DoStep: negative step size %g", communicationStepSize);
        return fmi3Error;
    }
    double stop = brc_snap_to_tick(c->e, currentCommunicationPoint + communicationStepSize);
    int rc = brc_advance(c->e, stop);
    if (!rc && brc_model.eager_events) rc = brc_process_due_events(c->e);
    *lastSuccessfulTime = c->e->t;
    c->signals_valid = 0;
    if (rc) return engine_error(c, "fmi3DoStep");
    return fmi3OK;
}
