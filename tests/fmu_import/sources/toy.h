/* A toy co-simulation FMU's instance and model API, shared by the FMI 2 and FMI 3 entry
 * points (fmi2_toy.c, fmi3_toy.c) and the two models (feedthrough.c, state_space.c).
 *
 * Value references by type: Float64 scalars 0..N_REAL-1 (0 is FMI 3's time), Int32 100+i,
 * Boolean 200+i, String 300+i, Float32 400+i, Float64[2] arrays 500+i. */
#ifndef TOY_H
#define TOY_H

#include <stdbool.h>
#include <stddef.h>

#define N_REAL 16
#define N_INT 4
#define N_BOOL 4
#define N_STRING 4
#define N_FLOAT32 4
#define N_ARRAY 4
#define STRING_LEN 64

typedef enum { TOY_INSTANTIATED, TOY_INITIALIZATION, TOY_STEP, TOY_TERMINATED, TOY_ERROR } ToyState;

typedef struct Toy Toy;

/* Passes one message to the importer's logger (error != 0: an error message). */
typedef void (*ToyLog)(const Toy *toy, int error, const char *message);

struct Toy {
    double real[N_REAL];
    int integer[N_INT];
    bool boolean[N_BOOL];
    char string[N_STRING][STRING_LEN];
    float float32[N_FLOAT32];
    double array[N_ARRAY][2];
    double time;
    ToyState state;
    ToyLog log;
    const void *callbacks;   /* FMI 2: the fmi2CallbackFunctions; FMI 3: the log callback */
    void *environment;
    char name[64];
};

/* The model: start values, outputs from the current values, one communication step. */
void toy_defaults(Toy *toy);
void toy_outputs(Toy *toy);
int toy_step(Toy *toy, double h);   /* 0: done; else logged an error */

/* Shared by both entry points (toy.c). */
void toy_reset(Toy *toy);
void toy_error(Toy *toy, const char *message);
int toy_check_vr(Toy *toy, unsigned vr, unsigned base, unsigned count, const char *type);

#endif
