/* StateSpace2's variables (tests/fmu_import/toy_fmus.py), a model that misbehaves on purpose:
 * compiled with -DCRASH=<mode>, it crashes in the first doStep ending after 0.05 s
 * (CRASH_SEGV: a write through a null pointer, signal 11; CRASH_ABORT: abort(), signal 6;
 * CRASH_EXIT: exit(0); CRASH_HANG: it never returns) or, with CRASH_INSTANTIATE, while it is instantiated. Without the
 * crash it integrates x' = -x (y1 = x1 = exp(-t)). */
#include <stdlib.h>

#include "toy.h"

#define CRASH_SEGV 1
#define CRASH_ABORT 2
#define CRASH_EXIT 3
#define CRASH_INSTANTIATE 4
#define CRASH_HANG 5

enum { vr_u1 = 1, vr_u2, vr_y1, vr_y2, vr_x1, vr_x2, vr_k, vr_c, vr_fail_after };

/* Not known to be null at compile time, so the write is not optimized away. */
int *volatile crash_pointer = NULL;

static void crash(void) {
#if CRASH == CRASH_HANG
    volatile int spin = 1;
    while (spin) {
    }
#elif CRASH == CRASH_ABORT
    abort();
#elif CRASH == CRASH_EXIT
    exit(0);
#else
    *crash_pointer = 1;
#endif
}

void toy_defaults(Toy *toy) {
#if CRASH == CRASH_INSTANTIATE
    crash();
#endif
    toy->real[vr_x1] = 1.0;
    toy->real[vr_x2] = -0.5;
    toy->real[vr_k] = 2.0;
    toy->real[vr_c] = 0.5;
    toy->real[vr_fail_after] = 1e9;
}

void toy_outputs(Toy *toy) {
    toy->real[vr_y1] = toy->real[vr_x1];
    toy->real[vr_y2] = toy->real[vr_x2];
}

int toy_step(Toy *toy, double h) {
    if (CRASH && CRASH != CRASH_INSTANTIATE && toy->time + h > 0.05 + 1e-9) crash();
    toy->real[vr_x1] -= h * toy->real[vr_x1];
    toy_outputs(toy);
    return 0;
}
