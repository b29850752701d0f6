/*
 * config.h - TankProcess: the fill tank of [P97] Sec. III, eqs. (24)-(25) (models.md B.2).
 * State x[0] = V, the liquid volume (gal).
 */
#ifndef TANK_PROCESS_CONFIG_H
#define TANK_PROCESS_CONFIG_H

#define N_STATES 1

/* Volume of the full fill tank (gal); above it the tank overflows. [seed] (models.md B.1) */
#define TANK_CAPACITY_GAL 10.0
/* Voltage at which the dc pump P1 saturates (V): the top of u's range. [seed] range,
 * saturation form [inferred] (models.md B.2, eq. (25)) */
#define PUMP_SATURATION_V 10.0

/* The tank has no non-ODE state. */
typedef struct {
    int unused;
} ModelExtra;

#endif
