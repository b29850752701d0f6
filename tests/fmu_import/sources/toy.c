/* What the FMI 2 and FMI 3 entry points share: reset to the start values, errors. */
#include <stdio.h>
#include <string.h>

#include "toy.h"

void toy_reset(Toy *toy) {
    memset(toy->real, 0, sizeof toy->real);
    memset(toy->integer, 0, sizeof toy->integer);
    memset(toy->boolean, 0, sizeof toy->boolean);
    memset(toy->string, 0, sizeof toy->string);
    memset(toy->float32, 0, sizeof toy->float32);
    memset(toy->array, 0, sizeof toy->array);
    toy->time = 0.0;
    toy->state = TOY_INSTANTIATED;
    toy_defaults(toy);
    toy_outputs(toy);
}

void toy_error(Toy *toy, const char *message) {
    toy->log(toy, 1, message);
}

int toy_check_vr(Toy *toy, unsigned vr, unsigned base, unsigned count, const char *type) {
    char text[128];
    if (vr >= base && vr < base + count) return 1;
    snprintf(text, sizeof text, "no %s variable with value reference %u", type, vr);
    toy_error(toy, text);
    return 0;
}
