/* Timing helpers shared by the C harnesses (C99 + POSIX clock_gettime). */
#ifndef WALKOPT_HARNESS_TIMING_H
#define WALKOPT_HARNESS_TIMING_H

#include <time.h>

/* Monotonic time [s]. */
static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* qsort comparison of doubles. */
static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#endif
