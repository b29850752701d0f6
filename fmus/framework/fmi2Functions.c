/*
 * fmi2Functions.c - the FMI 2.0 co-simulation entry points of every afc-hil plant FMU.
 * Everything model-specific is behind framework.h; functions the FMUs do not support
 * (FMU state, directional derivatives, input derivatives, model exchange) return
 * fmi2Error with a log line.
 */
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "framework.h"

#define INSTANCE ((ModelInstance *)c)
#define REQUIRE_INSTANCE(c)                                                                  \
    do {                                                                                     \
        if (!(c)) return fmi2Error;                                                          \
    } while (0)
#define NOT_SUPPORTED(name)                                                                  \
    do {                                                                                     \
        if (!c) return fmi2Error;                                                            \
        return (fmi2Status)fw_not_supported(INSTANCE, name);                                 \
    } while (0)

/* The FMI 2 logger is printf-like: pass the formatted message with '%' doubled. */
static void fmi2_sink(ModelInstance *m, Status status, const char *category, const char *message) {
    char escaped[2048];
    size_t i, j = 0;
    fmi2CallbackLogger logger = (fmi2CallbackLogger)m->logger;
    if (!logger) return;
    for (i = 0; message[i] && j + 2 < sizeof escaped; i++) {
        if (message[i] == '%') escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    logger(m->environment, m->instance_name, (fmi2Status)status, category, escaped);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    REQUIRE_INSTANCE(c);
    INSTANCE->logging_on = loggingOn ? true : false;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    void *logger = functions ? (void *)functions->logger : NULL;
    void *env = functions ? functions->componentEnvironment : NULL;
    (void)fmuResourceLocation;
    (void)visible;
    if (fmuType != fmi2CoSimulation) {
        ModelInstance probe = {0};
        probe.sink = fmi2_sink;
        probe.logger = logger;
        probe.environment = env;
        snprintf(probe.instance_name, sizeof probe.instance_name, "%s", instanceName ? instanceName : "");
        logError(&probe, "%s: only co-simulation is supported, not model exchange",
                 MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    return (fmi2Component)fw_instantiate(instanceName, fmuGUID, fmi2_sink, env, logger,
                                         loggingOn ? true : false);
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) fw_free(INSTANCE);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    REQUIRE_INSTANCE(c);
    if (INSTANCE->mode != MODE_INSTANTIATED) {
        logError(INSTANCE, "%s: setupExperiment is only allowed before initialization",
                 MODEL_IDENTIFIER_STRING);
        return fmi2Error;
    }
    INSTANCE->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    REQUIRE_INSTANCE(c);
    return (fmi2Status)fw_enter_initialization(INSTANCE, INSTANCE->time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    REQUIRE_INSTANCE(c);
    return (fmi2Status)fw_exit_initialization(INSTANCE);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    REQUIRE_INSTANCE(c);
    return (fmi2Status)fw_terminate(INSTANCE);
}

fmi2Status fmi2Reset(fmi2Component c) {
    REQUIRE_INSTANCE(c);
    return (fmi2Status)fw_reset(INSTANCE);
}

/* ---- getters and setters ------------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    size_t i;
    REQUIRE_INSTANCE(c);
    for (i = 0; i < nvr; i++) {
        if (vr[i] == 0) { /* FMI 3's `time`; FMI 2 has no variable 0 */
            logError(INSTANCE, "%s: no variable has value reference 0", MODEL_IDENTIFIER_STRING);
            return fmi2Error;
        }
        if (fw_get_real(INSTANCE, vr[i], &value[i]) != OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    size_t i;
    REQUIRE_INSTANCE(c);
    for (i = 0; i < nvr; i++) {
        int32_t v;
        if (fw_get_integer(INSTANCE, vr[i], &v) != OK) return fmi2Error;
        value[i] = (fmi2Integer)v;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    if (nvr == 0 && c) return fmi2OK;
    NOT_SUPPORTED("fmi2GetBoolean (the FMU has no Boolean variables)");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)vr;
    (void)value;
    if (nvr == 0 && c) return fmi2OK;
    NOT_SUPPORTED("fmi2GetString (the FMU has no String variables)");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Variables saved;
    Status status = OK;
    size_t i;
    REQUIRE_INSTANCE(c);
    fw_begin_set(INSTANCE, &saved);
    for (i = 0; i < nvr && status == OK; i++) {
        if (vr[i] == 0) {
            logError(INSTANCE, "%s: no variable has value reference 0", MODEL_IDENTIFIER_STRING);
            status = Error;
        } else {
            status = fw_set_real(INSTANCE, vr[i], value[i]);
        }
    }
    return (fmi2Status)fw_end_set(INSTANCE, &saved, status);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Variables saved;
    Status status = OK;
    size_t i;
    REQUIRE_INSTANCE(c);
    fw_begin_set(INSTANCE, &saved);
    for (i = 0; i < nvr && status == OK; i++) status = fw_set_integer(INSTANCE, vr[i], (int32_t)value[i]);
    return (fmi2Status)fw_end_set(INSTANCE, &saved, status);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    if (nvr == 0 && c) return fmi2OK;
    NOT_SUPPORTED("fmi2SetBoolean (the FMU has no Boolean variables)");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)vr;
    (void)value;
    if (nvr == 0 && c) return fmi2OK;
    NOT_SUPPORTED("fmi2SetString (the FMU has no String variables)");
}

/* ---- FMU state and derivatives: not supported ------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    NOT_SUPPORTED("fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    NOT_SUPPORTED("fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    NOT_SUPPORTED("fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    (void)size;
    NOT_SUPPORTED("fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    NOT_SUPPORTED("fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    NOT_SUPPORTED("fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    NOT_SUPPORTED("fmi2GetDirectionalDerivative");
}

/* ---- model exchange: not supported ------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c) { NOT_SUPPORTED("fmi2EnterEventMode (model exchange)"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    (void)eventInfo;
    NOT_SUPPORTED("fmi2NewDiscreteStates (model exchange)");
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    NOT_SUPPORTED("fmi2EnterContinuousTimeMode (model exchange)");
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    NOT_SUPPORTED("fmi2CompletedIntegratorStep (model exchange)");
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    (void)time;
    NOT_SUPPORTED("fmi2SetTime (model exchange)");
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x;
    (void)nx;
    NOT_SUPPORTED("fmi2SetContinuousStates (model exchange)");
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    (void)derivatives;
    (void)nx;
    NOT_SUPPORTED("fmi2GetDerivatives (model exchange)");
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    (void)ni;
    NOT_SUPPORTED("fmi2GetEventIndicators (model exchange)");
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x;
    (void)nx;
    NOT_SUPPORTED("fmi2GetContinuousStates (model exchange)");
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal;
    (void)nx;
    NOT_SUPPORTED("fmi2GetNominalsOfContinuousStates (model exchange)");
}

/* ---- co-simulation ----------------------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    NOT_SUPPORTED("fmi2SetRealInputDerivatives (inputs are held constant over a step)");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    NOT_SUPPORTED("fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE_INSTANCE(c);
    return (fmi2Status)fw_do_step(INSTANCE, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    NOT_SUPPORTED("fmi2CancelStep (doStep never returns fmi2Pending)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    NOT_SUPPORTED("fmi2GetStatus (doStep is synchronous)");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    REQUIRE_INSTANCE(c);
    if (s == fmi2LastSuccessfulTime) {
        *value = INSTANCE->time;
        return fmi2OK;
    }
    NOT_SUPPORTED("fmi2GetRealStatus for this status kind");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    NOT_SUPPORTED("fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    REQUIRE_INSTANCE(c);
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    NOT_SUPPORTED("fmi2GetBooleanStatus for this status kind");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    NOT_SUPPORTED("fmi2GetStringStatus");
}
