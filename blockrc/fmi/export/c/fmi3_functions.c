/* fmi3_functions.c -- the FMI 3.0 API of every blockrc FMU (ME and CS), shared by all
 * exports. The model itself is the generated `brc_model` (brc_model.h); its run-time
 * is brc_engine.c, its variables brc_access.c, and what FMI 2 and FMI 3 share is
 * brc_fmi.c: this file translates FMI 3's arguments and status codes. Compiled only
 * as part of fmu.c (on its own this file is empty); the FMI functions are its only
 * external symbols.
 *
 * Supported: Model Exchange (derivatives, outputs, event indicators of state events,
 * time events at sample ticks and announced instants, event iteration),
 * Co-Simulation (embedded solver that locates state events, doStep landing on event
 * instants,
 * output derivatives of order 1 when exported with them), array variables,
 * directional and adjoint derivatives, get/set/serialize FMU state (also into a
 * fresh instance). Not supported: scheduled execution, clocks, event mode in
 * co-simulation, early return, variable types other than Float64.
 */
#ifdef BRC_UNITY_BUILD
#include <stdlib.h>
#include "fmi3Functions.h"
#include "brc_access.h"
#include "brc_fmi.h"

typedef struct {
    BrcInstance base;          /* first: the version-independent part */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
} Fmi3Inst;

/* The words in which FMI 3 differs from FMI 2; brc_fmi_api.h defines the common functions. */
#define FMI_WORDS(pick) pick(3, Instance, Float64, FMUState, GetContinuousStateDerivatives)
#include "brc_fmi_api.h"

static void emit3(const BrcInstance *base, int status, const char *category, const char *text) {
    const Fmi3Inst *c = (const Fmi3Inst *)base;
    c->logger(c->env, (fmi3Status)status, category, text);
}

static fmi3Status unsupported(fmi3Instance inst, const char *function) {
    return STATUS(brc_refuse(BASE(inst), function, "not supported by this FMU"));
}

/* ------------------------------------------------------------------ life cycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logger, int cosim, const char *function) {
    char why[512];
    if (brc_can_instantiate(cosim, token, "instantiation token", function, why, sizeof(why))) {
        if (logger) logger(env, fmi3Error, "logStatusError", why);
        return NULL;
    }
    Fmi3Inst *c = (Fmi3Inst *)calloc(1, sizeof(Fmi3Inst));
    if (!c) return NULL;
    c->env = env;
    c->logger = logger;
    if (brc_init_instance(&c->base, name, cosim, loggingOn, logger ? emit3 : NULL)) {
        free(c);
        return NULL;
    }
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, 0,
                       "fmi3InstantiateModelExchange");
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
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, 1,
                       "fmi3InstantiateCoSimulation");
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

fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    brc_setup(BASE(inst), toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    return STATUS(brc_enter_initialization(BASE(inst)));
}

/* ------------------------------------------------------------------ values */
fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    return STATUS(brc_get_values(BASE(inst), vr, nvr, values, nValues, "fmi3GetFloat64"));
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    return STATUS(brc_set_values(BASE(inst), vr, nvr, values, nValues, "fmi3SetFloat64"));
}

#define BRC_NO_GET(NAME, T)                                                                                      \
    fmi3Status NAME(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nValues) { \
        (void)vr; (void)values; (void)nValues;                                                                 \
        return STATUS(brc_no_variables(BASE(inst), nvr, #NAME));                                                                      \
    }
#define BRC_NO_SET(NAME, T)                                                                                            \
    fmi3Status NAME(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const T values[], size_t nValues) { \
        (void)vr; (void)values; (void)nValues;                                                                       \
        return STATUS(brc_no_variables(BASE(inst), nvr, #NAME));                                                                            \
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
    return STATUS(brc_no_variables(BASE(inst), nvr, "fmi3GetBinary"));
}
fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return STATUS(brc_no_variables(BASE(inst), nvr, "fmi3SetBinary"));
}
fmi3Status fmi3GetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)values;
    return STATUS(brc_no_variables(BASE(inst), nvr, "fmi3GetClock"));
}
fmi3Status fmi3SetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)values;
    return STATUS(brc_no_variables(BASE(inst), nvr, "fmi3SetClock"));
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
fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte serialized[], size_t size, fmi3FMUState *state) {
    return STATUS(brc_deserialize_state(BASE(inst), serialized, size, state, "fmi3DeserializeFMUState"));
}

/* ------------------------------------------------------------------ derivatives */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    BrcInstance *c = BASE(inst);
    if (brc_directional_derivative(c->e, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                                   nSensitivity))
        return STATUS(brc_report_failure(c, "fmi3GetDirectionalDerivative"));
    return fmi3OK;
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    BrcInstance *c = BASE(inst);
    if (brc_adjoint_derivative(c->e, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity))
        return STATUS(brc_report_failure(c, "fmi3GetAdjointDerivative"));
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
    return update_discrete_states(inst, discreteStatesNeedUpdate, terminateSimulation,
                                  nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
                                  nextEventTimeDefined, nextEventTime, "fmi3UpdateDiscreteStates");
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
    return STATUS(brc_output_derivatives(BASE(inst), vr, nvr, (const int *)orders, values, nValues,
                                         "fmi3GetOutputDerivatives"));
}

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    int rc = brc_do_step(BASE(inst), currentCommunicationPoint, communicationStepSize, "fmi3DoStep");
    *lastSuccessfulTime = BASE(inst)->e->t;
    return STATUS(rc);
}

#endif /* BRC_UNITY_BUILD */
