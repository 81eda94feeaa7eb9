/*
 * Timing harness of the generated nonlinear MPC (C99): replays recorded closed-loop ticks through
 * walkopt_nmpc_step (parameters, NLP functions, SQP) in a C loop, in the mode given, the workspace carried from tick to
 * tick as in a real control loop (so the warm start is the real one), a fresh workspace at each
 * sample 0. Every tick is timed over REPEATS replays of the whole sequence; the minimum per tick
 * is kept. Prints median, p99 and max per tick [ns], and the solutions for checking.
 *
 * usage: bench_nmpc TICKS_FILE REPEATS OUT_FILE rti|converged
 * TICKS_FILE: int32 n_reference, count; float64 reference (n_reference x 3); then per tick:
 *   int32 sample, n_landed; float64 com_x[3], com_y[3], swing[2], landed (n_landed x 3)
 * OUT_FILE: per tick int32 status, int32 SQP iterations, float64 best time [s], float64
 *   w[WALKOPT_NL_NW] (of the last replay)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "harness_timing.h"

#include "walkopt_nmpc.h"

typedef struct {
    walkopt_lmpc_input in;
    double landed[WALKOPT_N_FOOTSTEPS * 3];
} tick;

int main(int argc, char **argv) {
    static walkopt_nmpc_workspace ws;
    walkopt_nmpc_output out;
    FILE *f, *o;
    int header[2], n_ref, count, repeats, i, rep, *status, *iterations;
    double *reference, *best, *w;
    tick *ticks;
    walkopt_nmpc_settings settings = {WALKOPT_NMPC_CONVERGED, WALKOPT_NL_MAX_ITER, WALKOPT_NL_TOL};
    if (argc != 5) return 2;
    if (strcmp(argv[4], "rti") == 0) settings.mode = WALKOPT_NMPC_RTI;
    else if (strcmp(argv[4], "converged") != 0) return 2;
    repeats = atoi(argv[2]);
    f = fopen(argv[1], "rb");
    if (f == NULL || fread(header, sizeof(int), 2, f) != 2) return 2;
    n_ref = header[0];
    count = header[1];
    reference = malloc((size_t)n_ref * 3 * sizeof(double));
    ticks = malloc((size_t)count * sizeof(tick));
    best = malloc((size_t)count * sizeof(double));
    status = malloc((size_t)count * sizeof(int));
    iterations = malloc((size_t)count * sizeof(int));
    w = malloc((size_t)count * WALKOPT_NL_NW * sizeof(double));
    if (!reference || !ticks || !best || !status || !iterations || !w) return 2;
    if (fread(reference, sizeof(double), (size_t)n_ref * 3, f) != (size_t)n_ref * 3) return 2;
    for (i = 0; i < count; ++i) {
        int ints[2];
        tick *t = &ticks[i];
        if (fread(ints, sizeof(int), 2, f) != 2) return 2;
        t->in.sample = ints[0];
        t->in.n_landed = ints[1];
        if (t->in.n_landed > WALKOPT_N_FOOTSTEPS) return 2;
        if (fread(t->in.com_x, sizeof(double), 3, f) != 3 || fread(t->in.com_y, sizeof(double), 3, f) != 3 ||
            fread(t->in.swing, sizeof(double), 2, f) != 2 ||
            fread(t->landed, sizeof(double), (size_t)t->in.n_landed * 3, f) != (size_t)t->in.n_landed * 3)
            return 2;
        t->in.footsteps = t->landed;
        t->in.reference = reference;
        t->in.n_reference = n_ref;
        best[i] = 1e30;
    }
    fclose(f);
    o = fopen(argv[3], "wb");
    if (o == NULL) return 2;
    for (rep = 0; rep < repeats; ++rep) {
        for (i = 0; i < count; ++i) {
            double t0, dt;
            if (ticks[i].in.sample == 0) walkopt_nmpc_init(&ws, &settings);
            t0 = now();
            status[i] = walkopt_nmpc_step(&ws, &ticks[i].in, &out);
            dt = now() - t0;
            if (dt < best[i]) best[i] = dt;
            if (rep == repeats - 1) {
                iterations[i] = out.iterations;
                memcpy(w + (size_t)i * WALKOPT_NL_NW, out.w, sizeof out.w);
            }
        }
    }
    for (i = 0; i < count; ++i) {
        fwrite(&status[i], sizeof(int), 1, o);
        fwrite(&iterations[i], sizeof(int), 1, o);
        fwrite(&best[i], sizeof(double), 1, o);
        fwrite(w + (size_t)i * WALKOPT_NL_NW, sizeof(double), WALKOPT_NL_NW, o);
    }
    fclose(o);
    qsort(best, (size_t)count, sizeof(double), cmp);
    printf("median_ns %.0f p99_ns %.0f max_ns %.0f\n", 1e9 * best[count / 2],
           1e9 * best[(int)(0.99 * (count - 1))], 1e9 * best[count - 1]);
    free(reference);
    free(ticks);
    free(best);
    free(status);
    free(iterations);
    free(w);
    return 0;
}
