/*
 * Timing harness of DAQP (the peer of wqp; its source is fetched by pip at bench time, never kept
 * in this repository: see walkopt/analysis/bench/c_mpc.py). Same QP sequence and the same warm start
 * as the generated MPC: DAQP's workspace is set up once (H factorised once), and per tick only f,
 * A and the bounds are updated (daqp_update_ldp) and the QP solved (daqp_solve), from the previous
 * tick's working set with the CoP rows shifted one sample earlier (DAQP's `sense`). The time per
 * tick is update + solve (the QP data given). The sequence is replayed REPEATS times, the working
 * set carried from tick to tick and reset at each sample 0; the minimum per tick is kept.
 *
 * usage: bench_daqp IN REPEATS OUT
 * IN:  int32 n, m, K, cop_rows, rows_per_sample; float64 H (n*n); then K times: float64 sample,
 *      g (n), A (m*n), lb (m), ub (m)
 * OUT: K times int32 exitflag, float64 x (n)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "harness_timing.h"

#include "api.h"
#include "utils.h"

/* One tick's record d (sample, g, A, lb, ub) into DAQP's f, A and bounds (infinities clipped). */
static void load(const double *d, int n, int m, double *f, double *A, double *bl, double *bu) {
    const double *lb = d + 1 + n + (size_t)m * n, *ub = lb + m;
    int i;
    memcpy(f, d + 1, (size_t)n * sizeof(double));
    memcpy(A, d + 1 + n, (size_t)m * (size_t)n * sizeof(double));
    for (i = 0; i < m; ++i) {
        bl[i] = lb[i] < -DAQP_INF ? -DAQP_INF : lb[i];
        bu[i] = ub[i] > DAQP_INF ? DAQP_INF : ub[i];
    }
}

int main(int argc, char **argv) {
    FILE *in, *out;
    int dims[5], n, m, K, cop_rows, rps, repeats, k, rep, i, *sense, *prev, *flags;
    size_t per;
    double *H, *data, *best, *f, *A, *bu, *bl, *x, *lam, *xs;
    DAQPProblem qp;
    DAQPWorkspace work;
    DAQPResult res;
    if (argc != 4) {
        fprintf(stderr, "usage: %s IN REPEATS OUT\n", argv[0]);
        return 2;
    }
    repeats = atoi(argv[2]);
    in = fopen(argv[1], "rb");
    if (in == NULL || fread(dims, sizeof(int), 5, in) != 5) return 2;
    n = dims[0];
    m = dims[1];
    K = dims[2];
    cop_rows = dims[3];
    rps = dims[4];
    per = 1 + (size_t)n + (size_t)m * (size_t)n + 2 * (size_t)m;
    H = malloc((size_t)n * (size_t)n * sizeof(double));
    data = malloc(per * (size_t)K * sizeof(double));
    best = malloc((size_t)K * sizeof(double));
    f = malloc((size_t)n * sizeof(double));
    A = malloc((size_t)m * (size_t)n * sizeof(double));
    bu = malloc((size_t)m * sizeof(double));
    bl = malloc((size_t)m * sizeof(double));
    x = malloc((size_t)n * sizeof(double));
    lam = malloc((size_t)m * sizeof(double));
    xs = malloc((size_t)K * (size_t)n * sizeof(double));
    sense = calloc((size_t)m, sizeof(int));
    prev = calloc((size_t)m, sizeof(int));
    flags = calloc((size_t)K, sizeof(int));
    if (!H || !data || !best || !f || !A || !bu || !bl || !x || !lam || !xs || !sense || !prev || !flags)
        return 2;
    if (fread(H, sizeof(double), (size_t)n * (size_t)n, in) != (size_t)n * (size_t)n) return 2;
    if (fread(data, sizeof(double), per * (size_t)K, in) != per * (size_t)K) return 2;
    fclose(in);
    memset(&qp, 0, sizeof qp);
    memset(&work, 0, sizeof work);
    qp.n = n;
    qp.m = m;
    qp.ms = 0;
    qp.H = H;
    qp.f = f;
    qp.A = A;
    qp.bupper = bu;
    qp.blower = bl;
    qp.sense = sense;
    res.x = x;
    res.lam = lam;
    /* set up once with the first tick's data: H factorised here, never again */
    load(data, n, m, f, A, bl, bu);
    if (setup_daqp(&qp, &work, NULL) < 0) return 3;
    for (k = 0; k < K; ++k) best[k] = 1e30;
    for (rep = 0; rep < repeats; ++rep) {
        for (k = 0; k < K; ++k) {
            const double *d = data + per * (size_t)k;
            double t0, dt;
            if ((int)d[0] == 0) {
                for (i = 0; i < m; ++i) prev[i] = 0;
            }
            /* the CoP rows one sample earlier, the other rows as they were */
            for (i = 0; i < m; ++i) sense[i] = 0;
            for (i = 0; i + rps < cop_rows; ++i) sense[i] = prev[i + rps];
            for (i = cop_rows; i < m; ++i) sense[i] = prev[i];
            load(d, n, m, f, A, bl, bu);
            t0 = now();
            daqp_update_ldp(DAQP_UPDATE_M + DAQP_UPDATE_v + DAQP_UPDATE_d + DAQP_UPDATE_sense, &work, &qp);
            daqp_solve(&res, &work);
            dt = now() - t0;
            if (dt < best[k]) best[k] = dt;
            for (i = 0; i < m; ++i) prev[i] = work.sense[i] & (DAQP_ACTIVE | DAQP_LOWER);
            if (rep == repeats - 1) {
                flags[k] = res.exitflag;
                memcpy(xs + (size_t)k * n, x, (size_t)n * sizeof(double));
            }
        }
    }
    out = fopen(argv[3], "wb");
    if (out == NULL) return 2;
    for (k = 0; k < K; ++k) {
        fwrite(&flags[k], sizeof(int), 1, out);
        fwrite(xs + (size_t)k * n, sizeof(double), (size_t)n, out);
    }
    fclose(out);
    qsort(best, (size_t)K, sizeof(double), cmp);
    printf("median_ns %.0f p99_ns %.0f max_ns %.0f\n", 1e9 * best[K / 2],
           1e9 * best[(int)(0.99 * (K - 1))], 1e9 * best[K - 1]);
    return 0; /* the process ends: DAQP's workspace and the buffers are not freed one by one */
}
