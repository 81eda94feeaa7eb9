/*
 * Timing harness of the generated MPC (C99): replays recorded closed-loop ticks through
 * walkopt_lmpc_step (QP data assembly + solve) in a C loop, the workspace carried from tick to
 * tick as in a real control loop (so the warm start is the real one), a fresh workspace at each
 * sample 0. Every tick is timed over REPEATS replays of the whole sequence; the minimum per tick
 * is kept. Prints median, p99 and max per tick [ns], and the solutions for checking. With a
 * generated directory that has walkopt_lmpc_parameters, the assembly alone (parameters + QP data,
 * the first part of walkopt_lmpc_step) is timed too, per tick in the same replays, and "solve"
 * is, per tick, the step's minimum less the assembly's.
 *
 * usage: bench_lmpc TICKS_FILE REPEATS OUT_FILE
 * TICKS_FILE: int32 n_reference, count; float64 reference (n_reference x 3); then per tick:
 *   int32 sample, n_landed; float64 com_x[3], com_y[3], swing[2], landed (n_landed x 3)
 * OUT_FILE: per tick int32 status, float64 u[WALKOPT_NV]
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include "harness_timing.h"

#include "walkopt_lmpc.h"

typedef struct {
    walkopt_lmpc_input in;
    double landed[WALKOPT_N_FOOTSTEPS * 3];
} tick;

#ifdef WALKOPT_N_LAYOUTS
/* The assembly of a tick, as walkopt_lmpc_step does it before solving. */
static double assembly_time(walkopt_lmpc_workspace *scratch, const walkopt_lmpc_input *in) {
    const double *arg[WALKOPT_CASADI_ARG + 1];
    double *res[WALKOPT_CASADI_RES + 1];
    double t0 = now();
    int i;
    walkopt_lmpc_parameters(in, scratch->param);
    for (i = 0; i < WALKOPT_N_INPUTS; ++i) arg[i] = scratch->param + walkopt_param_start[i];
    res[0] = scratch->g;
    res[1] = scratch->lba;
    res[2] = scratch->uba;
    walkopt_qp_data(arg, res, scratch->casadi_iw, scratch->casadi_w, 0);
    return now() - t0;
}
#endif

int main(int argc, char **argv) {
    static walkopt_lmpc_workspace ws, scratch;
    walkopt_lmpc_output out;
    FILE *f, *o;
    int header[2], n_ref, count, repeats, i, rep, *status;
    double *reference, *best, *assembly;
    tick *ticks;
    if (argc != 4) return 2;
    repeats = atoi(argv[2]);
    f = fopen(argv[1], "rb");
    if (f == NULL || fread(header, sizeof(int), 2, f) != 2) return 2;
    n_ref = header[0];
    count = header[1];
    reference = malloc((size_t)n_ref * 3 * sizeof(double));
    ticks = malloc((size_t)count * sizeof(tick));
    best = malloc((size_t)count * sizeof(double));
    assembly = malloc((size_t)count * sizeof(double));
    status = malloc((size_t)count * sizeof(int));
    if (!reference || !ticks || !best || !assembly || !status) return 2;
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
        best[i] = assembly[i] = 1e30;
    }
    fclose(f);
    o = fopen(argv[3], "wb");
    if (o == NULL) return 2;
    for (rep = 0; rep < repeats; ++rep) {
        for (i = 0; i < count; ++i) {
            double t0, dt;
            if (ticks[i].in.sample == 0) walkopt_lmpc_init(&ws);
            t0 = now();
            status[i] = walkopt_lmpc_step(&ws, &ticks[i].in, &out);
            dt = now() - t0;
            if (dt < best[i]) best[i] = dt;
#ifdef WALKOPT_N_LAYOUTS
            dt = assembly_time(&scratch, &ticks[i].in);
            if (dt < assembly[i]) assembly[i] = dt;
#endif
            if (rep == repeats - 1) {
                fwrite(&status[i], sizeof(int), 1, o);
                fwrite(out.u, sizeof(double), WALKOPT_NV, o);
            }
        }
    }
    fclose(o);
#ifdef WALKOPT_N_LAYOUTS
    for (i = 0; i < count; ++i) assembly[i] = best[i] - assembly[i]; /* the solve's share */
    qsort(assembly, (size_t)count, sizeof(double), cmp);
    printf("solve_median_ns %.0f solve_p99_ns %.0f ", 1e9 * assembly[count / 2],
           1e9 * assembly[(int)(0.99 * (count - 1))]);
#endif
    qsort(best, (size_t)count, sizeof(double), cmp);
    printf("median_ns %.0f p99_ns %.0f max_ns %.0f\n", 1e9 * best[count / 2],
           1e9 * best[(int)(0.99 * (count - 1))], 1e9 * best[count - 1]);
    free(reference);
    free(ticks);
    free(best);
    free(assembly);
    free(status);
    return 0;
}
