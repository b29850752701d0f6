/* The FMI 2.0 co-simulation entry points of a toy FMU (the model is feedthrough.c or
 * state_space.c). Terminate in the error state is refused, as the Reference-FMUs do. */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "toy.h"

static void log_fmi2(const Toy *toy, int error, const char *message) {
    const fmi2CallbackFunctions *cb = toy->callbacks;
    /* the message is the format itself (no arguments): an importer that does not expand
       varargs still shows it; the toy's messages contain no '%' */
    if (cb && cb->logger)
        cb->logger(cb->componentEnvironment, toy->name, error ? fmi2Error : fmi2OK, error ? "logError" : "log",
                   message);
}

static fmi2Status refuse(Toy *toy, const char *message) {
    toy_error(toy, message);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean loggingOn) {
    Toy *toy;
    (void)guid; (void)resources; (void)visible; (void)loggingOn;
    if (type != fmi2CoSimulation) return NULL;
    toy = calloc(1, sizeof *toy);
    if (!toy) return NULL;
    strncpy(toy->name, name ? name : "toy", sizeof toy->name - 1);
    toy->log = log_fmi2;
    toy->callbacks = callbacks;
    toy_reset(toy);
    return toy;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    Toy *toy = c;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    toy->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Toy *toy = c;
    if (toy->state != TOY_INSTANTIATED) return refuse(toy, "enterInitializationMode: not in the instantiated state");
    toy->state = TOY_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Toy *toy = c;
    if (toy->state != TOY_INITIALIZATION) return refuse(toy, "exitInitializationMode: not in initialization mode");
    toy_outputs(toy);
    toy->state = TOY_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Toy *toy = c;
    if (toy->state == TOY_ERROR) return refuse(toy, "terminate: the instance is in the error state");
    toy->state = TOY_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    toy_reset(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 0, N_REAL, "Real")) return fmi2Error;
        value[i] = toy->real[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Toy *toy = c;
    size_t i;
    if (toy->state == TOY_ERROR) return refuse(toy, "setReal: the instance is in the error state");
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 0, N_REAL, "Real")) return fmi2Error;
        toy->real[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 100, N_INT, "Integer")) return fmi2Error;
        value[i] = toy->integer[vr[i] - 100];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 100, N_INT, "Integer")) return fmi2Error;
        toy->integer[vr[i] - 100] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 200, N_BOOL, "Boolean")) return fmi2Error;
        value[i] = toy->boolean[vr[i] - 200];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 200, N_BOOL, "Boolean")) return fmi2Error;
        toy->boolean[vr[i] - 200] = value[i] != 0;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 300, N_STRING, "String")) return fmi2Error;
        value[i] = toy->string[vr[i] - 300];
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    Toy *toy = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!toy_check_vr(toy, vr[i], 300, N_STRING, "String")) return fmi2Error;
        strncpy(toy->string[vr[i] - 300], value[i] ? value[i] : "", STRING_LEN - 1);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Toy *toy = c;
    (void)noSetPrior;
    if (toy->state != TOY_STEP) return refuse(toy, "doStep: not in step mode");
    if (toy_step(toy, h)) {
        toy->state = TOY_ERROR;
        return fmi2Error;
    }
    toy->time = t + h;
    return fmi2OK;
}
