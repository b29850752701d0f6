/* Feedthrough: every input copied to its output, one pair per type (Float64, Int32,
 * Boolean, String; Float32 and a Float64[2] array in FMI 3), plus a Float64 gain. */
#include <string.h>

#include "toy.h"

enum { vr_float64_in = 1, vr_float64_out = 2, vr_gain = 3 };
enum { i_in = 0, i_out = 1, i_parameter = 2 };

void toy_defaults(Toy *toy) {
    toy->real[vr_gain] = 1.0;
    toy->integer[i_parameter] = 3;
}

void toy_outputs(Toy *toy) {
    toy->real[vr_float64_out] = toy->real[vr_gain] * toy->real[vr_float64_in];
    toy->integer[i_out] = toy->integer[i_in];
    toy->boolean[i_out] = toy->boolean[i_in];
    memcpy(toy->string[i_out], toy->string[i_in], STRING_LEN);
    toy->float32[i_out] = toy->float32[i_in];
    toy->array[i_out][0] = toy->array[i_in][0];
    toy->array[i_out][1] = toy->array[i_in][1];
}

int toy_step(Toy *toy, double h) {
    (void)h;
    toy_outputs(toy);
    return 0;
}
