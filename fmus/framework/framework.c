/*
 * framework.c - what every afc-hil plant FMU shares: value checks, the FMI state machine,
 * the fixed-step RK4 substeps of doStep and the logging (docs/architecture.md, docs/fmus.md).
 */
#include "framework.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- logging ----------------------------------------------------------------------------- */

static void log_v(ModelInstance *m, Status status, const char *category, const char *fmt,
                  va_list args) {
    char message[1024];
    if (!m || !m->sink) return;
    vsnprintf(message, sizeof message, fmt, args);
    m->sink(m, status, category, message);
}

void logError(ModelInstance *m, const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    log_v(m, Error, "logStatusError", fmt, args);
    va_end(args);
}

Status fw_not_supported(ModelInstance *m, const char *function) {
    logError(m, "%s: %s is not supported by this FMU", MODEL_IDENTIFIER_STRING, function);
    return Error;
}

/* ---- life cycle ---------------------------------------------------------------------------- */

ModelInstance *fw_instantiate(const char *instance_name, const char *token, LogSink sink,
                              void *environment, void *logger, bool logging_on) {
    ModelInstance probe = {0};
    ModelInstance *m;
    probe.sink = sink;
    probe.environment = environment;
    probe.logger = logger;
    snprintf(probe.instance_name, sizeof probe.instance_name, "%s",
             instance_name ? instance_name : MODEL_IDENTIFIER_STRING);
    if (token && strcmp(token, INSTANTIATION_TOKEN) != 0) {
        logError(&probe, "%s: instantiation token %s does not match this binary's %s",
                 MODEL_IDENTIFIER_STRING, token, INSTANTIATION_TOKEN);
        return NULL;
    }
    m = calloc(1, sizeof *m);
    if (!m) {
        logError(&probe, "%s: out of memory", MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    *m = probe;
    m->logging_on = logging_on;
    fw_reset(m);
    return m;
}

void fw_free(ModelInstance *m) { free(m); }

Status fw_reset(ModelInstance *m) {
    variables_set_defaults(&m->v);
    memset(m->x, 0, sizeof m->x); /* extra is zeroed by initialize_state, before any use */
    m->time = 0.0;
    m->mode = MODE_INSTANTIATED;
    m->state_ready = false;
    return OK;
}

/* The framework's own parameter check (every plant has `substep`), then the model's. */
static Status validate(ModelInstance *m) {
    if (!(m->v.substep > 0.0) || !isfinite(m->v.substep)) {
        logError(m, "%s: substep = %.17g s must be a finite number > 0", MODEL_IDENTIFIER_STRING,
                 m->v.substep);
        return Error;
    }
    return model_validate(m);
}

/* x[] and the outputs from the current parameters (the *_0 start values). */
static Status initialize_state(ModelInstance *m) {
    if (validate(m) != OK) return Error;
    memset(&m->extra, 0, sizeof m->extra);
    model_initialize(m);
    model_update_outputs(m);
    m->state_ready = true;
    return OK;
}

Status fw_enter_initialization(ModelInstance *m, double start_time) {
    if (m->mode != MODE_INSTANTIATED) {
        logError(m, "%s: enterInitializationMode is only allowed right after instantiate or reset",
                 MODEL_IDENTIFIER_STRING);
        return Error;
    }
    if (!isfinite(start_time)) {
        logError(m, "%s: start time %.17g is not finite", MODEL_IDENTIFIER_STRING, start_time);
        return Error;
    }
    m->time = start_time;
    m->mode = MODE_INITIALIZATION;
    m->state_ready = false;
    return OK;
}

Status fw_exit_initialization(ModelInstance *m) {
    if (m->mode != MODE_INITIALIZATION) {
        logError(m, "%s: exitInitializationMode called outside initialization mode",
                 MODEL_IDENTIFIER_STRING);
        return Error;
    }
    if (initialize_state(m) != OK) return Error;
    m->mode = MODE_STEP;
    return OK;
}

Status fw_terminate(ModelInstance *m) {
    m->mode = MODE_TERMINATED;
    return OK;
}

/* ---- doStep: fixed-step RK4 substeps (docs/architecture.md, "Model API") ------------------- */

/* One classic Runge-Kutta step of length h from (t, m->x), written exactly as the Python
 * emulators' rk4() so that both back ends agree to rounding:
 *   x(t+h) = x + h/6 (k1 + 2 k2 + 2 k3 + k4). */
static void rk4_substep(ModelInstance *m, double t, double h) {
    double k1[N_STATES], k2[N_STATES], k3[N_STATES], k4[N_STATES], xt[N_STATES];
    const double h2 = 0.5 * h;
    const double h6 = h / 6.0;
    int i;
    model_derivatives(m, t, m->x, k1);
    for (i = 0; i < N_STATES; i++) xt[i] = m->x[i] + h2 * k1[i];
    model_derivatives(m, t + h2, xt, k2);
    for (i = 0; i < N_STATES; i++) xt[i] = m->x[i] + h2 * k2[i];
    model_derivatives(m, t + h2, xt, k3);
    for (i = 0; i < N_STATES; i++) xt[i] = m->x[i] + h * k3[i];
    model_derivatives(m, t + h, xt, k4);
    for (i = 0; i < N_STATES; i++) m->x[i] = m->x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* Inputs and parameters need no check here: a set call refuses a non-finite or out-of-range
 * value and revalidates the parameters (fw_end_set), and exitInitializationMode validates them. */
static Status check_step(ModelInstance *m, double t, double h) {
    if (m->mode != MODE_STEP) {
        logError(m, "%s: doStep called before exitInitializationMode or after terminate",
                 MODEL_IDENTIFIER_STRING);
        return Error;
    }
    if (!(h > 0.0) || !isfinite(h)) {
        logError(m, "%s: communication step size %.17g s must be > 0", MODEL_IDENTIFIER_STRING, h);
        return Error;
    }
    if (!isfinite(t) || fabs(t - m->time) > 1e-9 * (1.0 + fabs(m->time))) {
        logError(m, "%s: current communication point %.17g s differs from the FMU's time %.17g s",
                 MODEL_IDENTIFIER_STRING, t, m->time);
        return Error;
    }
    if (h / m->v.substep > 1e9) {
        logError(m, "%s: step %.17g s would need more than 1e9 substeps of %.17g s",
                 MODEL_IDENTIFIER_STRING, h, m->v.substep);
        return Error;
    }
    return OK;
}

/* No state may leave [-FW_STATE_BOUND, FW_STATE_BOUND] (its SI unit): far beyond anything the
 * bench's plants reach, so a state beyond it means the run diverged (e.g. 1e300 V into the ideal
 * plant). The Python back end's twin: STATE_BOUND in plant_emulators/models/base.py. */
#define FW_STATE_BOUND 1e9

Status fw_do_step(ModelInstance *m, double t, double h) {
    const double hs = m->v.substep;
    long n, i;
    int k;
    if (check_step(m, t, h) != OK) return Error;
    n = (long)ceil(h / hs - 1e-9);
    if (n < 1) n = 1;
    for (i = 0; i < n; i++) {
        const double hi = (i < n - 1) ? hs : h - (double)(n - 1) * hs;
        const double ti = t + (double)i * hs;
        model_begin_substep(m, ti, hi);
        rk4_substep(m, ti, hi);
        model_end_substep(m, ti + hi, hi);
    }
    model_update_outputs(m);
    m->time = t + h;
    for (k = 0; k < N_STATES; k++) {
        if (!(fabs(m->x[k]) <= FW_STATE_BOUND)) { /* NaN fails the comparison too */
            logError(m, "%s: state x[%d] = %.17g is beyond the bound of 1e+09 at t = %.6g s (the run "
                     "diverged: the input or a parameter is beyond what the plant takes)",
                     MODEL_IDENTIFIER_STRING, k, m->x[k], m->time);
            return Error;
        }
    }
    return OK;
}

/* ---- getting and setting values --------------------------------------------------------- */

static const char *TYPE_NAMES[] = {"Real (Float64)", "Integer (Int32)"};

static const VariableInfo *lookup(ModelInstance *m, unsigned vr, VariableType type) {
    if (vr < 1 || vr > N_VARIABLES) {
        logError(m, "%s: no variable has value reference %u", MODEL_IDENTIFIER_STRING, vr);
        return NULL;
    }
    if (VARIABLE_INFO[vr].type != type) {
        logError(m, "%s: variable %s is %s, not %s", MODEL_IDENTIFIER_STRING, VARIABLE_INFO[vr].name,
                 TYPE_NAMES[VARIABLE_INFO[vr].type], TYPE_NAMES[type]);
        return NULL;
    }
    return &VARIABLE_INFO[vr];
}

/* Outputs read in initialization mode are computed from the parameters set so far. */
static Status prepare_read(ModelInstance *m, const VariableInfo *info) {
    if (m->mode == MODE_INITIALIZATION && !m->state_ready &&
        (info->causality == CAUSALITY_OUTPUT || info->causality == CAUSALITY_LOCAL))
        return initialize_state(m);
    return OK;
}

Status fw_get_real(ModelInstance *m, unsigned vr, double *value) {
    const VariableInfo *info;
    if (vr == 0) { /* the independent variable `time` (FMI 3) */
        *value = m->time;
        return OK;
    }
    if (!(info = lookup(m, vr, TYPE_REAL)) || prepare_read(m, info) != OK) return Error;
    variables_get_real(&m->v, vr, value);
    return OK;
}

Status fw_get_integer(ModelInstance *m, unsigned vr, int32_t *value) {
    const VariableInfo *info;
    if (!(info = lookup(m, vr, TYPE_INTEGER)) || prepare_read(m, info) != OK) return Error;
    variables_get_integer(&m->v, vr, value);
    return OK;
}

static Status check_settable(ModelInstance *m, const VariableInfo *info) {
    if (info->causality == CAUSALITY_OUTPUT || info->causality == CAUSALITY_LOCAL) {
        logError(m, "%s: %s is an %s and cannot be set", MODEL_IDENTIFIER_STRING, info->name,
                 info->causality == CAUSALITY_OUTPUT ? "output" : "internal variable");
        return Error;
    }
    if (m->mode == MODE_TERMINATED) {
        logError(m, "%s: cannot set %s after terminate", MODEL_IDENTIFIER_STRING, info->name);
        return Error;
    }
    if (info->causality == CAUSALITY_PARAMETER && info->variability == VARIABILITY_FIXED &&
        m->mode == MODE_STEP) {
        logError(m, "%s: fixed parameter %s cannot be set after initialization (only tunable "
                 "parameters can)", MODEL_IDENTIFIER_STRING, info->name);
        return Error;
    }
    return OK;
}

static Status check_range(ModelInstance *m, const VariableInfo *info, double value) {
    if (!isfinite(value)) {
        logError(m, "%s: %s = %.17g is not a finite number", MODEL_IDENTIFIER_STRING, info->name, value);
        return Error;
    }
    if (info->has_min && value < info->min) {
        logError(m, "%s: %s = %.17g is below its minimum %.17g", MODEL_IDENTIFIER_STRING, info->name,
                 value, info->min);
        return Error;
    }
    if (info->has_max && value > info->max) {
        logError(m, "%s: %s = %.17g is above its maximum %.17g", MODEL_IDENTIFIER_STRING, info->name,
                 value, info->max);
        return Error;
    }
    return OK;
}

void fw_begin_set(ModelInstance *m, Variables *saved) {
    *saved = m->v;
    m->params_changed = false;
}

static void note_set(ModelInstance *m, const VariableInfo *info) {
    if (info->causality == CAUSALITY_PARAMETER) {
        m->params_changed = true;
        if (m->mode != MODE_STEP) m->state_ready = false;
    }
}

Status fw_set_real(ModelInstance *m, unsigned vr, double value) {
    const VariableInfo *info = lookup(m, vr, TYPE_REAL);
    if (!info || check_settable(m, info) != OK || check_range(m, info, value) != OK) return Error;
    variables_set_real(&m->v, vr, value);
    note_set(m, info);
    return OK;
}

Status fw_set_integer(ModelInstance *m, unsigned vr, int32_t value) {
    const VariableInfo *info = lookup(m, vr, TYPE_INTEGER);
    if (!info || check_settable(m, info) != OK || check_range(m, info, (double)value) != OK) return Error;
    variables_set_integer(&m->v, vr, value);
    note_set(m, info);
    return OK;
}

Status fw_end_set(ModelInstance *m, const Variables *saved, Status status) {
    const bool tuned = m->params_changed && m->mode == MODE_STEP;
    if (status == OK && tuned) status = validate(m);
    if (status != OK) {
        m->v = *saved; /* all or nothing: the instance stays usable */
    } else if (tuned) {
        model_parameters_changed(m); /* before initialization, model_initialize does this work */
    }
    m->params_changed = false;
    return status;
}
