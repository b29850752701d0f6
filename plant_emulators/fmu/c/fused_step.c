/*
 * fused_step.c - one co-simulation step of an FMU in one native call: set the inputs, doStep,
 * get the outputs (plant_emulators/fmu/fused_step.py builds and loads it; docs/fmus.md,
 * "The fused step").
 *
 * A step through ctypes costs three foreign calls (setReal, doStep, getReal) and the Python
 * between them; this makes it one. The three FMI functions are called exactly as the bench
 * calls them one by one (same arguments, same order), through the FMU's own function
 * pointers, so the numbers are the FMU's: nothing here computes.
 *
 * The step's clock is the plan's own: doStep gets the plan's t and h, and t advances by h
 * (t = t + h, the addition the bench's Python clock makes) once doStep has succeeded. So the
 * call takes the plan alone: two C doubles handed in through ctypes cost ~0.35 us a step.
 *
 * Return value: 0 when every call returned OK or Warning; else (stage << 8) | status, stage
 * 1 = set the inputs, 2 = doStep, 3 = get the outputs, status the FMI status (> Warning) that
 * stopped it. A call that fails is the last one made.
 */
#include <stddef.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

enum { SET_INPUTS = 1, DO_STEP = 2, GET_OUTPUTS = 3 };

#define FAILED(stage, status) (((stage) << 8) | (int)(status))

/* One FMI 2.0 instance's step: the functions, the instance, the value references, buffers. */
typedef struct {
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealTYPE *get_real;
    fmi2Component instance;
    const fmi2ValueReference *input_vrs;
    size_t n_inputs;
    const fmi2Real *inputs;
    const fmi2ValueReference *output_vrs;
    size_t n_outputs;
    fmi2Real *outputs;
    double t; /* the current communication point (s), advanced by each successful doStep */
    double h; /* the communication step (s) */
} Fmi2Step;

/* One FMI 3.0 instance's step; doStep's four out-arguments are the caller's. */
typedef struct {
    fmi3SetFloat64TYPE *set_float64;
    fmi3DoStepTYPE *do_step;
    fmi3GetFloat64TYPE *get_float64;
    fmi3Instance instance;
    const fmi3ValueReference *input_vrs;
    size_t n_inputs;
    const fmi3Float64 *inputs;
    const fmi3ValueReference *output_vrs;
    size_t n_outputs;
    fmi3Float64 *outputs;
    fmi3Boolean *event_handling_needed;
    fmi3Boolean *terminate_simulation;
    fmi3Boolean *early_return;
    fmi3Float64 *last_successful_time;
    double t; /* as in Fmi2Step */
    double h;
} Fmi3Step;

int afc_fmi2_step(Fmi2Step *s) {
    fmi2Status status = s->set_real(s->instance, s->input_vrs, s->n_inputs, s->inputs);
    if (status > fmi2Warning) return FAILED(SET_INPUTS, status);
    status = s->do_step(s->instance, s->t, s->h, fmi2True);
    if (status > fmi2Warning) return FAILED(DO_STEP, status);
    s->t = s->t + s->h;
    status = s->get_real(s->instance, s->output_vrs, s->n_outputs, s->outputs);
    if (status > fmi2Warning) return FAILED(GET_OUTPUTS, status);
    return 0;
}

int afc_fmi3_step(Fmi3Step *s) {
    fmi3Status status = s->set_float64(s->instance, s->input_vrs, s->n_inputs, s->inputs, s->n_inputs);
    if (status > fmi3Warning) return FAILED(SET_INPUTS, status);
    status = s->do_step(s->instance, s->t, s->h, fmi3True, s->event_handling_needed, s->terminate_simulation,
                        s->early_return, s->last_successful_time);
    if (status > fmi3Warning) return FAILED(DO_STEP, status);
    s->t = s->t + s->h;
    status = s->get_float64(s->instance, s->output_vrs, s->n_outputs, s->outputs, s->n_outputs);
    if (status > fmi3Warning) return FAILED(GET_OUTPUTS, status);
    return 0;
}
