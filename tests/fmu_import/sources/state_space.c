/* StateSpace2: two inputs, two outputs, two states with start values of their own.
 *
 *     x1' = x2 + u1,    x2' = -k x1 - c x2 + u2,    y1 = x1,  y2 = x2
 *
 * integrated by classic RK4 in substeps of at most 1 ms. A step ending after fail_after (s)
 * fails (logged), leaving the instance in the error state. */
#include <math.h>
#include <stdio.h>

#include "toy.h"

enum { vr_u1 = 1, vr_u2, vr_y1, vr_y2, vr_x1, vr_x2, vr_k, vr_c, vr_fail_after };

void toy_defaults(Toy *toy) {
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

static void derivatives(const Toy *toy, const double x[2], double dx[2]) {
    const double *r = toy->real;
    dx[0] = x[1] + r[vr_u1];
    dx[1] = -r[vr_k] * x[0] - r[vr_c] * x[1] + r[vr_u2];
}

static void rk4(const Toy *toy, double x[2], double h) {
    double k1[2], k2[2], k3[2], k4[2], y[2];
    int i;
    derivatives(toy, x, k1);
    for (i = 0; i < 2; i++) y[i] = x[i] + 0.5 * h * k1[i];
    derivatives(toy, y, k2);
    for (i = 0; i < 2; i++) y[i] = x[i] + 0.5 * h * k2[i];
    derivatives(toy, y, k3);
    for (i = 0; i < 2; i++) y[i] = x[i] + h * k3[i];
    derivatives(toy, y, k4);
    for (i = 0; i < 2; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

int toy_step(Toy *toy, double h) {
    char text[128];
    double x[2] = {toy->real[vr_x1], toy->real[vr_x2]};
    int n = (int)ceil(h / 0.001 - 1e-9), i;
    if (toy->time + h > toy->real[vr_fail_after]) {
        snprintf(text, sizeof text, "the model fails after t = %g s", toy->real[vr_fail_after]);
        toy_error(toy, text);
        return 1;
    }
    if (n < 1) n = 1;
    for (i = 0; i < n; i++) rk4(toy, x, h / n);
    toy->real[vr_x1] = x[0];
    toy->real[vr_x2] = x[1];
    toy_outputs(toy);
    return 0;
}
