/*
 * framework.h - the model API shared by every afc-hil plant FMU (docs/architecture.md,
 * "Model API"; docs/fmus.md).
 *
 * A plant folder provides config.h (N_STATES, ModelExtra) and model.c (the seven model_*
 * functions below); the code generator writes variables.h (value references, the Variables
 * struct, defaults, the get/set switches and the bounds table) from fmus/<Name>/variables.toml.
 * The framework (framework.c, fmi2Functions.c, fmi3Functions.c) does everything else:
 * the FMI 2.0 / 3.0 co-simulation entry points, value checks, RK4 substeps and logging.
 */
#ifndef AFC_HIL_FRAMEWORK_H
#define AFC_HIL_FRAMEWORK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "config.h"    /* N_STATES, ModelExtra (per plant) */
#include "variables.h" /* generated from the variables table */

#ifndef N_STATES
#error "config.h must define N_STATES"
#endif

/** Result of a framework or model function; the values are those of fmi2Status/fmi3Status. */
typedef enum { OK = 0, Warning = 1, Error = 3 } Status;

/** Where an instance is in the FMI state machine. */
typedef enum {
    MODE_INSTANTIATED,   /* parameters and start values may be set */
    MODE_INITIALIZATION, /* between enter/exitInitializationMode */
    MODE_STEP,           /* doStep allowed; only inputs and tunable parameters may be set */
    MODE_TERMINATED
} Mode;

struct ModelInstance;

/** The FMI-version-specific sink of a log line (set by fmi2Functions.c / fmi3Functions.c). */
typedef void (*LogSink)(struct ModelInstance *m, Status status, const char *category,
                        const char *message);

typedef struct ModelInstance {
    Variables v;          /* every variable of the table, by name (generated struct) */
    double x[N_STATES];   /* the ODE state integrated by RK4 */
    double time;          /* simulated time (s) at the end of the last step */
    ModelExtra extra;     /* the model's non-ODE state (PRNG, held noise, counters) */

    /* framework bookkeeping */
    Mode mode;
    bool logging_on;        /* the importer's loggingOn (kept; the FMUs log only errors, always) */
    bool state_ready;       /* x[] initialized from the current parameters */
    bool params_changed;    /* a parameter was set in the current set call */
    char instance_name[128];
    LogSink sink;
    void *environment;      /* fmi2ComponentEnvironment / fmi3InstanceEnvironment */
    void *logger;           /* fmi2CallbackLogger / fmi3LogMessageCallback */
} ModelInstance;

/* ---- logging --------------------------------------------------------------------------- */

/** Log an error through the FMI logger callback (always, whatever loggingOn says). */
void logError(ModelInstance *m, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* ---- what each model.c implements (docs/architecture.md) -------------------------------- */

Status model_validate(ModelInstance *m);      /* parameters the physics refuses: logError + Error */
void model_initialize(ModelInstance *m);      /* x[] from the *_0 parameters, seed the PRNG */
void model_parameters_changed(ModelInstance *m); /* after a successful set of parameters in step mode */
void model_begin_substep(ModelInstance *m, double t, double h);
void model_derivatives(ModelInstance *m, double t, const double x[], double dx[]);
void model_end_substep(ModelInstance *m, double t, double h);
void model_update_outputs(ModelInstance *m);  /* x[] -> output variables */

/* ---- the framework, used by the FMI 2 and FMI 3 entry points ------------------------------- */

ModelInstance *fw_instantiate(const char *instance_name, const char *token, LogSink sink,
                              void *environment, void *logger, bool logging_on);
void fw_free(ModelInstance *m);
Status fw_reset(ModelInstance *m);
Status fw_enter_initialization(ModelInstance *m, double start_time);
Status fw_exit_initialization(ModelInstance *m);
Status fw_terminate(ModelInstance *m);
Status fw_do_step(ModelInstance *m, double t, double h);

Status fw_get_real(ModelInstance *m, unsigned vr, double *value);
Status fw_get_integer(ModelInstance *m, unsigned vr, int32_t *value);

/* A set call is atomic: fw_begin_set saves the variables, fw_set_* check and store one
 * value, fw_end_set re-validates the parameters (after initialization) and restores the
 * saved values if anything failed, or else calls model_parameters_changed (in step mode,
 * when a parameter was set). */
void fw_begin_set(ModelInstance *m, Variables *saved);
Status fw_set_real(ModelInstance *m, unsigned vr, double value);
Status fw_set_integer(ModelInstance *m, unsigned vr, int32_t value);
Status fw_end_set(ModelInstance *m, const Variables *saved, Status status);

Status fw_not_supported(ModelInstance *m, const char *function);

#endif /* AFC_HIL_FRAMEWORK_H */
