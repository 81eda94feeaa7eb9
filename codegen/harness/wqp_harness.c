/*
 * Test and timing harness of wqp (C99). Reads QPs from a binary file, solves them in order
 * (each one warm-started, optionally, from the previous active set shifted by `shift` rows for
 * the first `shifted_rows` two-sided rows), writes the solutions and statuses, and prints the
 * median and 99th-percentile time per solve.
 *
 * usage: wqp_harness IN OUT REPEATS SHIFT SHIFTED_ROWS
 * IN:  int32 n, m, K, has_G; then K times: J = L^-T (n*n, H = L L'), g (n), A (m*n), lb (m), ub (m), and
 *      with has_G G = A H^-1 A' (m*m), as float64
 * OUT: K times: int32 status, int32 iterations, float64 x (n)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "harness_timing.h"

#include "wqp.h"

int main(int argc, char **argv) {
    FILE *in, *out;
    int dims[4], n, m, K, has_G, repeats, shift, shifted_rows, k, rep, i, n_warm = 0;
    size_t per;
    double *data, *x, *times, *wd;
    int *wi, *warm;
    wqp_work w;
    if (argc != 6) {
        fprintf(stderr, "usage: %s IN OUT REPEATS SHIFT SHIFTED_ROWS\n", argv[0]);
        return 2;
    }
    repeats = atoi(argv[3]);
    shift = atoi(argv[4]);
    shifted_rows = atoi(argv[5]);
    in = fopen(argv[1], "rb");
    if (in == NULL || fread(dims, sizeof(int), 4, in) != 4) return 2;
    n = dims[0];
    m = dims[1];
    K = dims[2];
    has_G = dims[3];
    per = (size_t)n * (size_t)n + (size_t)n + (size_t)m * (size_t)n + 2 * (size_t)m +
          (has_G ? (size_t)m * (size_t)m : 0);
    data = malloc(per * (size_t)K * sizeof(double)); /* the harness may allocate; wqp does not */
    x = malloc((size_t)n * sizeof(double));
    times = malloc((size_t)K * (size_t)repeats * sizeof(double));
    wd = malloc(wqp_doubles(n, m) * sizeof(double));
    wi = malloc(wqp_ints(n, m) * sizeof(int));
    warm = malloc((size_t)n * sizeof(int));
    if (!data || !x || !times || !wd || !wi || !warm) return 2;
    if (fread(data, sizeof(double), per * (size_t)K, in) != per * (size_t)K) return 2;
    fclose(in);
    if (wqp_init(&w, n, m) != WQP_SOLVED) return 2;
    out = fopen(argv[2], "wb");
    if (out == NULL) return 2;
    for (k = 0; k < K; ++k) {
        const double *d = data + per * (size_t)k;
        wqp_qp qp;
        int status = 0;
        qp.n = n;
        qp.m = m;
        qp.J = d;
        qp.g = qp.J + (size_t)n * (size_t)n;
        qp.A = qp.g + n;
        qp.lb = qp.A + (size_t)m * (size_t)n;
        qp.ub = qp.lb + m;
        qp.G = has_G ? qp.ub + m : NULL;
        qp.A_row = qp.A_col = NULL;
        qp.A_val = NULL;
        qp.J_end = NULL;
        qp.G_row = qp.G_col = NULL;
        qp.G_val = NULL;
        qp.row_scale = NULL;
        for (rep = 0; rep < repeats; ++rep) {
            double t0 = now();
            status = wqp_solve(&qp, &w, wd, wi, warm, n_warm, x);
            times[k * repeats + rep] = now() - t0;
        }
        fwrite(&status, sizeof(int), 1, out);
        fwrite(&w.iterations, sizeof(int), 1, out);
        fwrite(x, sizeof(double), (size_t)n, out);
        /* next warm start: this active set, rows of the first block moved back by `shift` */
        n_warm = 0;
        for (i = 0; i < w.n_active; ++i) {
            int c = wqp_active(wi)[i], row = c / 2;
            if (row < shifted_rows) {
                if (row - shift >= 0) warm[n_warm++] = 2 * (row - shift) + c % 2;
            } else {
                warm[n_warm++] = c;
            }
        }
    }
    fclose(out);
    qsort(times, (size_t)K * (size_t)repeats, sizeof(double), cmp);
    printf("median_ns %.0f p99_ns %.0f max_ns %.0f\n", 1e9 * times[(size_t)K * (size_t)repeats / 2],
           1e9 * times[(size_t)((double)K * repeats * 0.99)], 1e9 * times[(size_t)K * (size_t)repeats - 1]);
    free(data);
    free(x);
    free(times);
    free(wd);
    free(wi);
    free(warm);
    return 0;
}
