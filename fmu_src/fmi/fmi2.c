/* The FMI 2.0 API (Model Exchange and Co-Simulation) over the core in fmu.c. */
#include <string.h>

#include "fmi2Functions.h"
#include "fmu.h"

#define INST ((FmuInstance *)c)
#define RETURN_IF_NULL(c) \
    if ((c) == NULL) return fmi2Error

/* The FMI 2.0 logger is variadic (printf-like): the message is passed as the
 * format with every '%' doubled, so that it prints verbatim. */
static void fmi2_log_adapter(const FmuInstance *inst, FmuStatus status, const char *category,
                             const char *message) {
    char escaped[2048];
    size_t j = 0;
    for (size_t i = 0; message[i] != '\0' && j + 2 < sizeof(escaped); i++) {
        if (message[i] == '%') escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    const fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->log_callback;
    logger((fmi2ComponentEnvironment)inst->log_env, inst->name, (fmi2Status)status, category,
           escaped);
}

const char *fmi2GetTypesPlatform(void) {
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void) {
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_set_debug_logging(INST, "fmi2SetDebugLogging", loggingOn,
                                             nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL) return NULL;
    const FmuGenericFunction callback = (FmuGenericFunction)functions->logger;
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        FmuInstance probe;
        memset(&probe, 0, sizeof(probe));
        probe.name = (char *)(instanceName != NULL ? instanceName : "?");
        probe.log_adapter = fmi2_log_adapter;
        probe.log_callback = callback;
        probe.log_env = functions->componentEnvironment;
        fmu_log(&probe, FMU_ERROR, LOG_STATUS_ERROR, "fmi2Instantiate: unknown fmuType %d",
                (int)fmuType);
        return NULL;
    }
    return fmu_instantiate(2, fmuType == fmi2CoSimulation ? FMU_CO_SIMULATION
                                                          : FMU_MODEL_EXCHANGE,
                           instanceName, fmuGUID, fmi2_log_adapter, callback,
                           functions->componentEnvironment, loggingOn,
                           functions->allocateMemory, functions->freeMemory);
}

void fmi2FreeInstance(fmi2Component c) {
    fmu_free(INST);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_setup_experiment(INST, "fmi2SetupExperiment", toleranceDefined,
                                            tolerance, startTime, stopTimeDefined, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_enter_initialization_mode(INST, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_exit_initialization_mode(INST, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_terminate(INST, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_reset(INST, "fmi2Reset");
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_real(INST, "fmi2GetReal", vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_integer(INST, "fmi2GetInteger", vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)value;
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_no_such_type(INST, "fmi2GetBoolean", vr, nvr, "Boolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_no_such_type(INST, "fmi2GetString", vr, nvr, "String");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_set_real(INST, "fmi2SetReal", vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_set_integer(INST, "fmi2SetInteger", vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)value;
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_no_such_type(INST, "fmi2SetBoolean", vr, nvr, "Boolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_no_such_type(INST, "fmi2SetString", vr, nvr, "String");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_fmu_state(INST, "fmi2GetFMUstate", FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_set_fmu_state(INST, "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_free_fmu_state(INST, "fmi2FreeFMUstate", FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    RETURN_IF_NULL(c);
    if (size == NULL) {
        fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR, "fmi2SerializedFMUstateSize: size is NULL");
        return fmi2Error;
    }
    *size = fmu_serialized_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_serialize_fmu_state(INST, "fmi2SerializeFMUstate", FMUstate,
                                               (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_deserialize_fmu_state(INST, "fmi2DeSerializeFMUstate",
                                                 (const unsigned char *)serializedState, size,
                                                 FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown,
        (void)dvUnknown;
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_not_supported(INST, "fmi2GetDirectionalDerivative",
                                         "providesDirectionalDerivative is false");
}

/* ------------------------------------------------------------ Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_enter_event_mode(INST, "fmi2EnterEventMode");
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    RETURN_IF_NULL(c);
    if (eventInfo == NULL) {
        fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR, "fmi2NewDiscreteStates: eventInfo is NULL");
        return fmi2Error;
    }
    int values_changed = 0;
    const FmuStatus status =
        fmu_update_discrete_states(INST, "fmi2NewDiscreteStates", &values_changed);
    if (status != FMU_OK) return (fmi2Status)status;
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = values_changed ? fmi2True : fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_enter_continuous_time_mode(INST, "fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    RETURN_IF_NULL(c);
    const FmuStatus status = fmu_completed_integrator_step(INST, "fmi2CompletedIntegratorStep");
    if (status != FMU_OK) return (fmi2Status)status;
    if (enterEventMode != NULL) *enterEventMode = fmi2False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_set_time(INST, "fmi2SetTime", time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_set_continuous_states(INST, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_derivatives(INST, "fmi2GetDerivatives", derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_event_indicators(INST, "fmi2GetEventIndicators",
                                                eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_continuous_states(INST, "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                             size_t nx) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_get_nominals(INST, "fmi2GetNominalsOfContinuousStates", x_nominal,
                                        nx);
}

/* ------------------------------------------------------------- Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr, (void)order, (void)value;
    RETURN_IF_NULL(c);
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)fmu_not_supported(INST, "fmi2SetRealInputDerivatives",
                                         "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr, (void)order, (void)value;
    RETURN_IF_NULL(c);
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)fmu_not_supported(INST, "fmi2GetRealOutputDerivatives",
                                         "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_do_step(INST, "fmi2DoStep", currentCommunicationPoint,
                                   communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    RETURN_IF_NULL(c);
    return (fmi2Status)fmu_not_supported(INST, "fmi2CancelStep",
                                         "fmi2DoStep never returns fmi2Pending");
}

static fmi2Status check_status_query(fmi2Component c, const char *fn, const void *value) {
    if (fmu_check_kind(INST, fn, FMU_CO_SIMULATION) != FMU_OK) return fmi2Error;
    if (value == NULL) {
        fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR, "%s: value is NULL", fn);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    RETURN_IF_NULL(c);
    if (check_status_query(c, "fmi2GetStatus", value) != fmi2OK) return fmi2Error;
    fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR,
            "fmi2GetStatus: status kind %d is only defined after fmi2Pending, which this FMU "
            "never returns", (int)s);
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    RETURN_IF_NULL(c);
    if (check_status_query(c, "fmi2GetRealStatus", value) != fmi2OK) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) {
        fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR,
                "fmi2GetRealStatus: only fmi2LastSuccessfulTime is a Real status, got %d",
                (int)s);
        return fmi2Error;
    }
    *value = INST->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    RETURN_IF_NULL(c);
    if (check_status_query(c, "fmi2GetIntegerStatus", value) != fmi2OK) return fmi2Error;
    fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR,
            "fmi2GetIntegerStatus: no Integer status is defined (kind %d)", (int)s);
    return fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    RETURN_IF_NULL(c);
    if (check_status_query(c, "fmi2GetBooleanStatus", value) != fmi2OK) return fmi2Error;
    if (s != fmi2Terminated) {
        fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR,
                "fmi2GetBooleanStatus: only fmi2Terminated is a Boolean status, got %d", (int)s);
        return fmi2Error;
    }
    /* After a discarded step the plant cannot go on: it asks to terminate. */
    *value = INST->state == ST_STEP_FAILED ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    RETURN_IF_NULL(c);
    if (check_status_query(c, "fmi2GetStringStatus", value) != fmi2OK) return fmi2Error;
    fmu_log(INST, FMU_ERROR, LOG_STATUS_ERROR,
            "fmi2GetStringStatus: status kind %d is only defined after fmi2Pending", (int)s);
    return fmi2Error;
}
