/* fmi2_functions.c -- the FMI 2.0 API of every blockrc FMU (ME and CS), shared by all
 * exports. The model itself is the generated `brc_model` (brc_model.h); its run-time
 * is brc_engine.c, its variables brc_access.c, and what FMI 2 and FMI 3 share is
 * brc_fmi.c: this file translates FMI 2's arguments and status codes. Compiled only
 * as part of fmu.c (on its own this file is empty); the FMI functions are its only
 * external symbols.
 *
 * Supported: Model Exchange (derivatives, outputs, event indicators of state events,
 * time events at sample ticks and announced instants, event iteration),
 * Co-Simulation (embedded solver that locates state events, doStep landing on event
 * instants, input derivatives of order 1, output derivatives of order 1 when
 * exported with them), directional derivatives, get/set/serialize FMU state (also into a fresh
 * instance). Not supported: asynchronous steps, integer/boolean/string variables
 * (the model has none).
 */
#ifdef BRC_UNITY_BUILD
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
#include "brc_access.h"
#include "brc_fmi.h"

/* Some copies of fmi2Functions.h (FMPy's) ignore FMI2_FUNCTION_PREFIX; the standard's
   does what this does. The function definitions below then carry the prefix. */
#ifdef FMI2_FUNCTION_PREFIX
#undef fmi2FullName
#define brc_fmi2_paste(a, b) a##b
#define brc_fmi2_paste_b(a, b) brc_fmi2_paste(a, b)
#define fmi2FullName(name) brc_fmi2_paste_b(FMI2_FUNCTION_PREFIX, name)
#endif

typedef struct {
    BrcInstance base;          /* first: the version-independent part */
    fmi2CallbackFunctions cb;
} Fmi2Instance;

/* The words in which FMI 2 differs from FMI 3; brc_fmi_api.h defines the common functions. */
#define FMI_WORDS(pick) pick(2, Component, Real, FMUstate, GetDerivatives)
#include "brc_fmi_api.h"

static void emit2(const BrcInstance *base, int status, const char *category, const char *text) {
    const Fmi2Instance *c = (const Fmi2Instance *)base;
    c->cb.logger(c->cb.componentEnvironment, base->name, (fmi2Status)status, category, "%s", text);
}

/* ------------------------------------------------------------------ common */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    char why[512];
    if (brc_can_instantiate(fmuType == fmi2CoSimulation, fmuGUID, "GUID", "fmi2Instantiate", why, sizeof(why))) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError", "%s", why);
        return NULL;
    }
    Fmi2Instance *c = (Fmi2Instance *)calloc(1, sizeof(Fmi2Instance));
    if (!c) return NULL;
    c->cb = *functions;
    if (brc_init_instance(&c->base, instanceName, fmuType == fmi2CoSimulation, loggingOn, emit2)) {
        free(c);
        return NULL;
    }
    return c;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    return STATUS(brc_setup(BASE(comp), toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) { return STATUS(brc_enter_initialization(BASE(comp))); }

/* ------------------------------------------------------------------ values */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return STATUS(brc_get_values(BASE(comp), vr, nvr, value, nvr, "fmi2GetReal"));
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return STATUS(brc_set_values(BASE(comp), vr, nvr, value, nvr, "fmi2SetReal"));
}

#define BRC_NO_GET(NAME, T)                                                                  \
    fmi2Status NAME(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, T value[]) { \
        (void)vr; (void)value;                                                               \
        return STATUS(brc_no_variables(BASE(comp), nvr, #NAME));                             \
    }
#define BRC_NO_SET(NAME, T)                                                                        \
    fmi2Status NAME(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const T value[]) { \
        (void)vr; (void)value;                                                                     \
        return STATUS(brc_no_variables(BASE(comp), nvr, #NAME));                                   \
    }
BRC_NO_GET(fmi2GetInteger, fmi2Integer)
BRC_NO_GET(fmi2GetBoolean, fmi2Boolean)
BRC_NO_GET(fmi2GetString, fmi2String)
BRC_NO_SET(fmi2SetInteger, fmi2Integer)
BRC_NO_SET(fmi2SetBoolean, fmi2Boolean)
BRC_NO_SET(fmi2SetString, fmi2String)

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    return STATUS(brc_deserialize_state(BASE(comp), (const unsigned char *)serialized, size, state,
                                        "fmi2DeSerializeFMUstate"));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    BrcInstance *c = BASE(comp);
    if (brc_directional_derivative(c->e, vUnknown, nUnknown, vKnown, nKnown, dvKnown, nKnown, dvUnknown, nUnknown))
        return STATUS(brc_report_failure(c, "fmi2GetDirectionalDerivative"));
    return fmi2OK;
}

/* ------------------------------------------------------------------ model exchange */
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    return update_discrete_states(comp, &info->newDiscreteStatesNeeded, &info->terminateSimulation,
                                  &info->nominalsOfContinuousStatesChanged, &info->valuesOfContinuousStatesChanged,
                                  &info->nextEventTimeDefined, &info->nextEventTime, "fmi2NewDiscreteStates");
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    BrcInstance *c = BASE(comp);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)brc_model.n_vars || brc_model.vars[vr[i]].kind != BRC_VAR_INPUT ||
            order[i] != 1) {
            brc_log(c, BRC_ERROR, "logStatusError",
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
    return STATUS(brc_output_derivatives(BASE(comp), vr, nvr, order, value, nvr, "fmi2GetRealOutputDerivatives"));
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    return STATUS(brc_do_step(BASE(comp), currentCommunicationPoint, communicationStepSize, "fmi2DoStep"));
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return STATUS(brc_refuse(BASE(comp), "fmi2CancelStep", "steps are never asynchronous"));
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)comp; (void)s;
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    if (s == fmi2LastSuccessfulTime) {
        *value = BASE(comp)->e->t;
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
