/* The FMI 3.0 co-simulation entry points of a toy FMU (the model is feedthrough.c or
 * state_space.c). Terminate in the error state is refused, as the Reference-FMUs do. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "toy.h"

static void log_fmi3(const Toy *toy, int error, const char *message) {
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)toy->callbacks;
    if (logger) logger(toy->environment, error ? fmi3Error : fmi3OK, error ? "logError" : "log", message);
}

static fmi3Status refuse(Toy *toy, const char *message) {
    toy_error(toy, message);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Toy *toy = calloc(1, sizeof *toy);
    (void)token; (void)resources; (void)visible; (void)loggingOn; (void)eventModeUsed;
    (void)earlyReturnAllowed; (void)required; (void)nRequired; (void)intermediateUpdate;
    if (!toy) return NULL;
    strncpy(toy->name, name ? name : "toy", sizeof toy->name - 1);
    toy->log = log_fmi3;
    toy->callbacks = (const void *)logMessage;
    toy->environment = environment;
    toy_reset(toy);
    return toy;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDefined, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDefined, fmi3Float64 stop) {
    Toy *toy = c;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (toy->state != TOY_INSTANTIATED) return refuse(toy, "enterInitializationMode: not in the instantiated state");
    toy->time = start;
    toy->state = TOY_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Toy *toy = c;
    if (toy->state != TOY_INITIALIZATION) return refuse(toy, "exitInitializationMode: not in initialization mode");
    toy_outputs(toy);
    toy->state = TOY_STEP;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    Toy *toy = c;
    if (toy->state == TOY_ERROR) return refuse(toy, "terminate: the instance is in the error state");
    toy->state = TOY_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    toy_reset(c);
    return fmi3OK;
}

/* Float64 scalars (value reference < 100, 0 = time) and Float64[2] arrays (500 + i). */
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 value[],
                          size_t nValues) {
    Toy *toy = c;
    size_t i, k = 0;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= 500 && toy_check_vr(toy, vr[i], 500, N_ARRAY, "Float64[2]") && k + 2 <= nValues) {
            value[k++] = toy->array[vr[i] - 500][0];
            value[k++] = toy->array[vr[i] - 500][1];
        } else if (vr[i] < 500 && toy_check_vr(toy, vr[i], 0, N_REAL, "Float64") && k < nValues) {
            value[k++] = vr[i] == 0 ? toy->time : toy->real[vr[i]];
        } else {
            return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 value[],
                          size_t nValues) {
    Toy *toy = c;
    size_t i, k = 0;
    if (toy->state == TOY_ERROR) return refuse(toy, "setFloat64: the instance is in the error state");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= 500 && toy_check_vr(toy, vr[i], 500, N_ARRAY, "Float64[2]") && k + 2 <= nValues) {
            toy->array[vr[i] - 500][0] = value[k++];
            toy->array[vr[i] - 500][1] = value[k++];
        } else if (vr[i] > 0 && vr[i] < 500 && toy_check_vr(toy, vr[i], 1, N_REAL - 1, "Float64") && k < nValues) {
            toy->real[vr[i]] = value[k++];
        } else {
            return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float32 value[],
                          size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 400, N_FLOAT32, "Float32")) return fmi3Error;
        value[i] = toy->float32[vr[i] - 400];
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float32 value[],
                          size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 400, N_FLOAT32, "Float32")) return fmi3Error;
        toy->float32[vr[i] - 400] = value[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 value[],
                        size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 100, N_INT, "Int32")) return fmi3Error;
        value[i] = toy->integer[vr[i] - 100];
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 value[],
                        size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 100, N_INT, "Int32")) return fmi3Error;
        toy->integer[vr[i] - 100] = value[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean value[],
                          size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 200, N_BOOL, "Boolean")) return fmi3Error;
        value[i] = toy->boolean[vr[i] - 200];
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean value[],
                          size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 200, N_BOOL, "Boolean")) return fmi3Error;
        toy->boolean[vr[i] - 200] = value[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String value[],
                         size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 300, N_STRING, "String")) return fmi3Error;
        value[i] = toy->string[vr[i] - 300];
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String value[],
                         size_t nValues) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (!toy_check_vr(toy, vr[i], 300, N_STRING, "String")) return fmi3Error;
        strncpy(toy->string[vr[i] - 300], value[i] ? value[i] : "", STRING_LEN - 1);
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Toy *toy = c;
    (void)noSetPrior;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = t;
    if (toy->state != TOY_STEP) return refuse(toy, "doStep: not in step mode");
    if (toy_step(toy, h)) {
        toy->state = TOY_ERROR;
        return fmi3Error;
    }
    toy->time = t + h;
    *lastSuccessfulTime = toy->time;
    return fmi3OK;
}
