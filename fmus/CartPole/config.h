/* config.h - the cart-pole's state size and extra state (docs/architecture.md, "Model API"). */
#ifndef CART_POLE_CONFIG_H
#define CART_POLE_CONFIG_H

/* x[0] pole_angle (rad), x[1] pole_rate (rad/s), x[2] cart_position (m), x[3] cart_velocity (m/s) */
#define N_STATES 4

/* The cart-pole has no non-ODE state (no noise, no end stops). */
typedef struct {
    int unused;
} ModelExtra;

#endif
