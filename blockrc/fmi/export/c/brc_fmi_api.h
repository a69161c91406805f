/* brc_fmi_api.h -- the FMI functions that FMI 2 and FMI 3 define alike, written once.
 *
 * Not an ordinary header: fmi2_functions.c and fmi3_functions.c include it after
 * their version's header, having defined the words in which the versions differ as
 *   #define FMI_WORDS(pick) pick(version, instance, real, state, derivatives)
 * FMI 2: pick(2, Component, Real, FMUstate, GetDerivatives) (fmi2Component,
 * fmi2Real, fmi2GetFMUstate, fmi2GetDerivatives); FMI 3: pick(3, Instance, Float64,
 * FMUState, GetContinuousStateDerivatives). Every function forwards to brc_fmi.c; a
 * function name built with FMI(...) is expanded again by the version's header
 * (FMI2_FUNCTION_PREFIX / FMI3_FUNCTION_PREFIX).
 */
#define FMI_PICK_VERSION(v, inst, real, state, deriv) v
#define FMI_PICK_INSTANCE(v, inst, real, state, deriv) inst
#define FMI_PICK_REAL(v, inst, real, state, deriv) real
#define FMI_PICK_STATE(v, inst, real, state, deriv) state
#define FMI_PICK_DERIVATIVES(v, inst, real, state, deriv) deriv
#define FMI_VERSION FMI_WORDS(FMI_PICK_VERSION)
#define FMI_INSTANCE_WORD FMI_WORDS(FMI_PICK_INSTANCE)
#define FMI_REAL_WORD FMI_WORDS(FMI_PICK_REAL)
#define FMI_STATE_WORD FMI_WORDS(FMI_PICK_STATE)
#define FMI_DERIVATIVES_WORD FMI_WORDS(FMI_PICK_DERIVATIVES)
#define FMI_PASTE_(v, a, w, b) fmi##v##a##w##b
#define FMI_PASTE(v, a, w, b) FMI_PASTE_(v, a, w, b)
#define FMI_STR_(x) #x
#define FMI_STR(x) FMI_STR_(x)
/* fmiN<name> and its name as a string, for messages */
#define FMI(name) FMI_PASTE(FMI_VERSION, name, , )
#define FMI_NAME(name) "fmi" FMI_STR(FMI_VERSION) #name
/* the FMU-state functions fmiN<a><FMUstate><b> and their names */
#define FMI_STATE_FN(a, b) FMI_PASTE(FMI_VERSION, a, FMI_STATE_WORD, b)
#define FMI_STATE_NAME(a, b) "fmi" FMI_STR(FMI_VERSION) #a FMI_STR(FMI_STATE_WORD) #b
#define FMI_INSTANCE FMI_PASTE(FMI_VERSION, FMI_INSTANCE_WORD, , )
#define FMI_REAL FMI_PASTE(FMI_VERSION, FMI_REAL_WORD, , )
#define FMI_FMU_STATE FMI_PASTE(FMI_VERSION, FMI_STATE_WORD, , )
#define FMI_DERIVATIVES FMI_PASTE(FMI_VERSION, FMI_DERIVATIVES_WORD, , )
#define FMI_DERIVATIVES_NAME "fmi" FMI_STR(FMI_VERSION) FMI_STR(FMI_DERIVATIVES_WORD)
/* the version-independent part of an instance (each version's instance starts with it) */
#define BASE(inst) ((BrcInstance *)(inst))
#define STATUS(rc) ((FMI(Status))(rc))

FMI(Status) FMI(SetDebugLogging)(FMI_INSTANCE inst, FMI(Boolean) loggingOn, size_t n, const FMI(String) categories[]) {
    return STATUS(brc_set_debug_logging(BASE(inst), loggingOn, n, categories, FMI_NAME(SetDebugLogging)));
}

void FMI(FreeInstance)(FMI_INSTANCE inst) {
    if (!inst) return;
    brc_free_instance(BASE(inst));
    free(inst);
}

FMI(Status) FMI(ExitInitializationMode)(FMI_INSTANCE inst) {
    return STATUS(brc_exit_initialization(BASE(inst), FMI_NAME(ExitInitializationMode)));
}

FMI(Status) FMI(Terminate)(FMI_INSTANCE inst) {
    BASE(inst)->e->phase = BRC_PHASE_TERMINATED;
    return FMI(OK);
}

FMI(Status) FMI(Reset)(FMI_INSTANCE inst) {
    brc_reset(BASE(inst)->e);
    return FMI(OK);
}

/* ------------------------------------------------------------------ FMU state */
FMI(Status) FMI_STATE_FN(Get, )(FMI_INSTANCE inst, FMI_FMU_STATE *state) {
    return STATUS(brc_get_state(BASE(inst), state, FMI_STATE_NAME(Get, )));
}

FMI(Status) FMI_STATE_FN(Set, )(FMI_INSTANCE inst, FMI_FMU_STATE state) {
    return STATUS(brc_set_state(BASE(inst), state, FMI_STATE_NAME(Set, )));
}

FMI(Status) FMI_STATE_FN(Free, )(FMI_INSTANCE inst, FMI_FMU_STATE *state) {
    (void)inst;
    brc_free_state(state);
    return FMI(OK);
}

FMI(Status) FMI_STATE_FN(Serialized, Size)(FMI_INSTANCE inst, FMI_FMU_STATE state, size_t *size) {
    (void)inst;
    *size = brc_state_bytes(state);
    return FMI(OK);
}

FMI(Status) FMI_STATE_FN(Serialize, )(FMI_INSTANCE inst, FMI_FMU_STATE state, FMI(Byte) serialized[], size_t size) {
    return STATUS(brc_serialize_state(BASE(inst), state, (unsigned char *)serialized, size,
                                      FMI_STATE_NAME(Serialize, )));
}

/* ------------------------------------------------------------------ model exchange */
FMI(Status) FMI(EnterEventMode)(FMI_INSTANCE inst) {
    (void)inst;
    return FMI(OK);
}

FMI(Status) FMI(EnterContinuousTimeMode)(FMI_INSTANCE inst) {
    (void)inst;
    return FMI(OK);
}

/* One event update; FMI 2's fmi2NewDiscreteStates unpacks its fmi2EventInfo into this. */
static FMI(Status) update_discrete_states(FMI_INSTANCE inst, FMI(Boolean) *discreteStatesNeedUpdate,
                                          FMI(Boolean) *terminateSimulation,
                                          FMI(Boolean) *nominalsOfContinuousStatesChanged,
                                          FMI(Boolean) *valuesOfContinuousStatesChanged,
                                          FMI(Boolean) *nextEventTimeDefined, FMI_REAL *nextEventTime,
                                          const char *function) {
    BrcEventInfo ev;
    int rc = brc_update_discrete_states(BASE(inst), &ev, function);
    if (rc == BRC_ERROR) return FMI(Error);
    *discreteStatesNeedUpdate = ev.discrete_states_need_update ? FMI(True) : FMI(False);
    *terminateSimulation = ev.terminate ? FMI(True) : FMI(False);
    *nominalsOfContinuousStatesChanged = ev.nominals_changed ? FMI(True) : FMI(False);
    *valuesOfContinuousStatesChanged = ev.values_changed ? FMI(True) : FMI(False);
    *nextEventTimeDefined = ev.next_time_defined ? FMI(True) : FMI(False);
    *nextEventTime = ev.next_time_defined ? ev.next_time : 0.0;
    return STATUS(rc);
}

FMI(Status) FMI(CompletedIntegratorStep)(FMI_INSTANCE inst, FMI(Boolean) noSetFMUStatePriorToCurrentPoint,
                                         FMI(Boolean) *enterEventMode, FMI(Boolean) *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    int enter, terminate;
    int rc = brc_completed_integrator_step(BASE(inst), &enter, &terminate, FMI_NAME(CompletedIntegratorStep));
    *enterEventMode = enter ? FMI(True) : FMI(False);
    *terminateSimulation = terminate ? FMI(True) : FMI(False);
    return STATUS(rc);
}

FMI(Status) FMI(SetTime)(FMI_INSTANCE inst, FMI_REAL time) {
    brc_set_time(BASE(inst)->e, time);
    return FMI(OK);
}

FMI(Status) FMI(SetContinuousStates)(FMI_INSTANCE inst, const FMI_REAL x[], size_t nx) {
    return STATUS(brc_set_continuous_states(BASE(inst), x, nx, FMI_NAME(SetContinuousStates)));
}

FMI(Status) FMI_DERIVATIVES(FMI_INSTANCE inst, FMI_REAL derivatives[], size_t nx) {
    return STATUS(brc_get_derivatives(BASE(inst), derivatives, nx, FMI_DERIVATIVES_NAME));
}

FMI(Status) FMI(GetEventIndicators)(FMI_INSTANCE inst, FMI_REAL eventIndicators[], size_t ni) {
    return STATUS(brc_get_event_indicators(BASE(inst), eventIndicators, ni, FMI_NAME(GetEventIndicators)));
}

FMI(Status) FMI(GetContinuousStates)(FMI_INSTANCE inst, FMI_REAL x[], size_t nx) {
    return STATUS(brc_get_continuous_states(BASE(inst), x, nx, FMI_NAME(GetContinuousStates)));
}

FMI(Status) FMI(GetNominalsOfContinuousStates)(FMI_INSTANCE inst, FMI_REAL nominals[], size_t nx) {
    return STATUS(brc_get_nominals(BASE(inst), nominals, nx, FMI_NAME(GetNominalsOfContinuousStates)));
}
