/*
 * fmi3Functions.c - the FMI 3.0 co-simulation entry points of every afc-hil plant FMU.
 * Float64 and Int32 variables are supported (the table's Real and Integer); every other
 * type, FMU state, derivatives, clocks, model exchange and scheduled execution return
 * fmi3Error with a log line. Value reference 0 is the independent variable `time`.
 */
#include <stdio.h>
#include <string.h>

#include "fmi3Functions.h"
#include "framework.h"

#define INSTANCE ((ModelInstance *)instance)
#define REQUIRE_INSTANCE()                                                                   \
    do {                                                                                     \
        if (!instance) return fmi3Error;                                                     \
    } while (0)
#define NOT_SUPPORTED(name)                                                                  \
    do {                                                                                     \
        if (!instance) return fmi3Error;                                                     \
        return (fmi3Status)fw_not_supported(INSTANCE, name);                                 \
    } while (0)

static void fmi3_sink(ModelInstance *m, Status status, const char *category, const char *message) {
    fmi3LogMessageCallback log = (fmi3LogMessageCallback)m->logger;
    if (log) log(m->environment, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    REQUIRE_INSTANCE();
    INSTANCE->logging_on = loggingOn ? true : false;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   MODEL_IDENTIFIER_STRING ": only co-simulation is supported, not model exchange");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)eventModeUsed; /* hasEventMode="false": the FMU never asks for event handling */
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return (fmi3Instance)fw_instantiate(instanceName, instantiationToken, fmi3_sink,
                                        instanceEnvironment, (void *)logMessage,
                                        loggingOn ? true : false);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   MODEL_IDENTIFIER_STRING ": only co-simulation is supported, not scheduled execution");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (instance) fw_free(INSTANCE);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    REQUIRE_INSTANCE();
    return (fmi3Status)fw_enter_initialization(INSTANCE, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    REQUIRE_INSTANCE();
    return (fmi3Status)fw_exit_initialization(INSTANCE);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { NOT_SUPPORTED("fmi3EnterEventMode"); }

fmi3Status fmi3Terminate(fmi3Instance instance) {
    REQUIRE_INSTANCE();
    return (fmi3Status)fw_terminate(INSTANCE);
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    REQUIRE_INSTANCE();
    return (fmi3Status)fw_reset(INSTANCE);
}

/* ---- Float64 and Int32 ------------------------------------------------------------------------ */

static fmi3Status check_counts(ModelInstance *m, size_t nvr, size_t nValues) {
    if (nvr != nValues) {
        logError(m, "%s: %zu values for %zu value references (every variable is a scalar)",
                 MODEL_IDENTIFIER_STRING, nValues, nvr);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    size_t i;
    REQUIRE_INSTANCE();
    if (check_counts(INSTANCE, nValueReferences, nValues) != fmi3OK) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (fw_get_real(INSTANCE, valueReferences[i], &values[i]) != OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    size_t i;
    REQUIRE_INSTANCE();
    if (check_counts(INSTANCE, nValueReferences, nValues) != fmi3OK) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (fw_get_integer(INSTANCE, valueReferences[i], &values[i]) != OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    Variables saved;
    Status status = OK;
    size_t i;
    REQUIRE_INSTANCE();
    if (check_counts(INSTANCE, nValueReferences, nValues) != fmi3OK) return fmi3Error;
    fw_begin_set(INSTANCE, &saved);
    for (i = 0; i < nValueReferences && status == OK; i++) {
        if (valueReferences[i] == 0) {
            logError(INSTANCE, "%s: time (value reference 0) cannot be set", MODEL_IDENTIFIER_STRING);
            status = Error;
        } else {
            status = fw_set_real(INSTANCE, valueReferences[i], values[i]);
        }
    }
    return (fmi3Status)fw_end_set(INSTANCE, &saved, status);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    Variables saved;
    Status status = OK;
    size_t i;
    REQUIRE_INSTANCE();
    if (check_counts(INSTANCE, nValueReferences, nValues) != fmi3OK) return fmi3Error;
    fw_begin_set(INSTANCE, &saved);
    for (i = 0; i < nValueReferences && status == OK; i++)
        status = fw_set_integer(INSTANCE, valueReferences[i], values[i]);
    return (fmi3Status)fw_end_set(INSTANCE, &saved, status);
}

/* Every other type: the FMU has no variable of it (an empty call is fine). */
#define UNSUPPORTED_GET(Type, CType)                                                          \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, CType values[], size_t nValues) {       \
        (void)valueReferences;                                                                \
        (void)values;                                                                         \
        (void)nValues;                                                                        \
        if (instance && nValueReferences == 0) return fmi3OK;                                 \
        NOT_SUPPORTED("fmi3Get" #Type " (the FMU has no " #Type " variables)");               \
    }
#define UNSUPPORTED_SET(Type, CType)                                                          \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const CType values[], size_t nValues) { \
        (void)valueReferences;                                                                \
        (void)values;                                                                         \
        (void)nValues;                                                                        \
        if (instance && nValueReferences == 0) return fmi3OK;                                 \
        NOT_SUPPORTED("fmi3Set" #Type " (the FMU has no " #Type " variables)");               \
    }
#define UNSUPPORTED_TYPE(Type, CType) UNSUPPORTED_GET(Type, CType) UNSUPPORTED_SET(Type, CType)

UNSUPPORTED_TYPE(Float32, fmi3Float32)
UNSUPPORTED_TYPE(Int8, fmi3Int8)
UNSUPPORTED_TYPE(UInt8, fmi3UInt8)
UNSUPPORTED_TYPE(Int16, fmi3Int16)
UNSUPPORTED_TYPE(UInt16, fmi3UInt16)
UNSUPPORTED_TYPE(UInt32, fmi3UInt32)
UNSUPPORTED_TYPE(Int64, fmi3Int64)
UNSUPPORTED_TYPE(UInt64, fmi3UInt64)
UNSUPPORTED_TYPE(Boolean, fmi3Boolean)
UNSUPPORTED_TYPE(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (instance && nValueReferences == 0) return fmi3OK;
    NOT_SUPPORTED("fmi3GetBinary (the FMU has no Binary variables)");
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (instance && nValueReferences == 0) return fmi3OK;
    NOT_SUPPORTED("fmi3SetBinary (the FMU has no Binary variables)");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    NOT_SUPPORTED("fmi3GetClock (the FMU has no clocks)");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    NOT_SUPPORTED("fmi3SetClock (the FMU has no clocks)");
}

/* ---- dependencies, FMU state, derivatives: not supported ---------------------------------- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    NOT_SUPPORTED("fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    NOT_SUPPORTED("fmi3GetVariableDependencies");
}
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)FMUState;
    NOT_SUPPORTED("fmi3GetFMUState");
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    (void)FMUState;
    NOT_SUPPORTED("fmi3SetFMUState");
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)FMUState;
    NOT_SUPPORTED("fmi3FreeFMUState");
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    (void)size;
    NOT_SUPPORTED("fmi3SerializedFMUStateSize");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    (void)FMUState;
    (void)serializedState;
    (void)size;
    NOT_SUPPORTED("fmi3SerializeFMUState");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    (void)serializedState;
    (void)size;
    (void)FMUState;
    NOT_SUPPORTED("fmi3DeserializeFMUState");
}

#define DERIVATIVE_ARGS                                                                       \
    fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,              \
        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, \
        fmi3Float64 sensitivity[], size_t nSensitivity
#define UNUSED_DERIVATIVE_ARGS                                                                \
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,     \
        (void)sensitivity, (void)nSensitivity

fmi3Status fmi3GetDirectionalDerivative(DERIVATIVE_ARGS) {
    UNUSED_DERIVATIVE_ARGS;
    NOT_SUPPORTED("fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(DERIVATIVE_ARGS) {
    UNUSED_DERIVATIVE_ARGS;
    NOT_SUPPORTED("fmi3GetAdjointDerivative");
}

/* ---- configuration mode, clocks, discrete states: not supported ------------------------------ */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    NOT_SUPPORTED("fmi3EnterConfigurationMode (no structural parameters)");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    NOT_SUPPORTED("fmi3ExitConfigurationMode (no structural parameters)");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences, (void)nValueReferences, (void)intervals, (void)qualifiers;
    NOT_SUPPORTED("fmi3GetIntervalDecimal (no clocks)");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions, (void)qualifiers;
    NOT_SUPPORTED("fmi3GetIntervalFraction (no clocks)");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    NOT_SUPPORTED("fmi3GetShiftDecimal (no clocks)");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    NOT_SUPPORTED("fmi3GetShiftFraction (no clocks)");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences, (void)nValueReferences, (void)intervals;
    NOT_SUPPORTED("fmi3SetIntervalDecimal (no clocks)");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    NOT_SUPPORTED("fmi3SetIntervalFraction (no clocks)");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    NOT_SUPPORTED("fmi3SetShiftDecimal (no clocks)");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    NOT_SUPPORTED("fmi3SetShiftFraction (no clocks)");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    NOT_SUPPORTED("fmi3EvaluateDiscreteStates (no event mode)");
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate, (void)terminateSimulation, (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged, (void)nextEventTimeDefined, (void)nextEventTime;
    NOT_SUPPORTED("fmi3UpdateDiscreteStates (no event mode)");
}

/* ---- model exchange: not supported ------------------------------------------------------------- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    NOT_SUPPORTED("fmi3EnterContinuousTimeMode (model exchange)");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    NOT_SUPPORTED("fmi3CompletedIntegratorStep (model exchange)");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    NOT_SUPPORTED("fmi3SetTime (model exchange)");
}
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates, (void)nContinuousStates;
    NOT_SUPPORTED("fmi3SetContinuousStates (model exchange)");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    (void)derivatives, (void)nContinuousStates;
    NOT_SUPPORTED("fmi3GetContinuousStateDerivatives (model exchange)");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    (void)eventIndicators, (void)nEventIndicators;
    NOT_SUPPORTED("fmi3GetEventIndicators (model exchange)");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates, (void)nContinuousStates;
    NOT_SUPPORTED("fmi3GetContinuousStates (model exchange)");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    (void)nominals, (void)nContinuousStates;
    NOT_SUPPORTED("fmi3GetNominalsOfContinuousStates (model exchange)");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators;
    NOT_SUPPORTED("fmi3GetNumberOfEventIndicators (model exchange)");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates;
    NOT_SUPPORTED("fmi3GetNumberOfContinuousStates (model exchange)");
}

/* ---- co-simulation ------------------------------------------------------------------------------ */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    REQUIRE_INSTANCE();
    if (INSTANCE->mode != MODE_STEP) {
        logError(INSTANCE, "%s: enterStepMode called before exitInitializationMode",
                 MODEL_IDENTIFIER_STRING);
        return fmi3Error;
    }
    return fmi3OK; /* without event mode the FMU is in step mode after initialization */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)valueReferences, (void)nValueReferences, (void)orders, (void)values, (void)nValues;
    NOT_SUPPORTED("fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE_INSTANCE();
    status = fw_do_step(INSTANCE, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INSTANCE->time;
    return (fmi3Status)status;
}

/* ---- scheduled execution: not supported -------------------------------------------------------- */

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference, (void)activationTime;
    NOT_SUPPORTED("fmi3ActivateModelPartition (scheduled execution)");
}
