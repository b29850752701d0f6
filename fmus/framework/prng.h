/* prng.h: the FMUs' pseudo-random numbers, bit-identical to plant_emulators/prng.py.
 *
 * xoshiro256** 1.0 (Blackman & Vigna 2018) seeded through splitmix64 (Steele, Lea & Flood
 * 2014) from the Integer parameter `seed` (int32, sign-extended to 64 bits);
 * uniform doubles (next() >> 11) * 0x1.0p-53 in [0, 1); Box-Muller normals in pairs,
 * z0 = sqrt(-2 ln u1) cos(2 pi u2) first, then z1 = sqrt(-2 ln u1) sin(2 pi u2) (cached),
 * u1 = 1 - uniform() in (0, 1], u2 = uniform(). libm log, sqrt, cos, sin, as Python's math.
 *
 * Header only: every function is static inline; the state lives in the model's ModelExtra.
 */
#ifndef AFC_HIL_PRNG_H
#define AFC_HIL_PRNG_H

#include <math.h>
#include <stdint.h>

#define PRNG_TWO_PI 6.283185307179586 /* 2 pi rounded to double, as _TWO_PI in prng.py */

typedef struct {
    uint64_t s[4];     /* xoshiro256** state */
    double spare;      /* the cached second normal of a Box-Muller pair */
    int has_spare;     /* 1 if `spare` is the next normal */
} Prng;

/* One splitmix64 step: advances *state and returns its output. */
static inline uint64_t prng_splitmix64(uint64_t *state) {
    uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static inline uint64_t prng_rotl(const uint64_t x, int k) {
    return (x << k) | (x >> (64 - k));
}

/* Seed the state with the first four splitmix64 outputs from `seed` (sign-extended). */
static inline void prng_seed(Prng *g, int32_t seed) {
    uint64_t state = (uint64_t)(int64_t)seed;
    for (int i = 0; i < 4; i++) {
        g->s[i] = prng_splitmix64(&state);
    }
    g->spare = 0.0;
    g->has_spare = 0;
}

/* xoshiro256**: the next 64-bit output. */
static inline uint64_t prng_next(Prng *g) {
    uint64_t *s = g->s;
    const uint64_t result = prng_rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = prng_rotl(s[3], 45);
    return result;
}

/* A double in [0, 1). */
static inline double prng_uniform(Prng *g) {
    return (double)(prng_next(g) >> 11) * 0x1.0p-53;
}

/* A standard normal draw (Box-Muller, cosine first, then the cached sine). */
static inline double prng_normal(Prng *g) {
    if (g->has_spare) {
        g->has_spare = 0;
        return g->spare;
    }
    const double u1 = 1.0 - prng_uniform(g);
    const double u2 = prng_uniform(g);
    const double radius = sqrt(-2.0 * log(u1));
    const double angle = PRNG_TWO_PI * u2;
    g->spare = radius * sin(angle);
    g->has_spare = 1;
    return radius * cos(angle);
}

#endif /* AFC_HIL_PRNG_H */
