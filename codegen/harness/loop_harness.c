/* A pushed closed-loop run through walkopt_loop (a generated directory's walkopt_loop.c): the run
 * recorded, then judged from a copy of the state just before the push, and a few refused inputs.
 * Used by tests/test_fast_loop.py under AddressSanitizer and UBSan.
 *
 *   loop_harness PUSH_SAMPLE PUSH_INDEX DVX DVY    (5 ms fine grid: 20 instants per T)
 *
 * Prints "ticks N fine F landed L failure S diverged D" and "event E time T value V", one line
 * each; exits 1 when an entry point refuses a valid input or accepts an invalid one. */
#include <stdio.h>
#include <stdlib.h>

#include "walkopt_loop.h"

#define SUB 20
#define FINE (WALKOPT_TICKS * SUB + 1)

static double states[(WALKOPT_TICKS + 1) * 6], jerks[WALKOPT_TICKS * 2];
static double planned[WALKOPT_TICKS * 2], solve_time[WALKOPT_TICKS];
static double fine_time[FINE], fine_com[FINE * 6], fine_swing[FINE * 2];
static int fine_step[FINE];
static walkopt_loop_state st, before;

/* The sole's vertices (CCW) from its edges: vertex e + 1 is where edges e and e + 1 meet. */
static void sole_vertices(double *v) {
    int e;
    for (e = 0; e < WALKOPT_V; ++e) {
        const int f = (e + 1) % WALKOPT_V;
        const double *a = walkopt_sole_normals + 2 * e, *b = walkopt_sole_normals + 2 * f;
        const double det = a[0] * b[1] - a[1] * b[0];
        v[2 * f] = (walkopt_sole_offsets[e] * b[1] - a[1] * walkopt_sole_offsets[f]) / det;
        v[2 * f + 1] = (a[0] * walkopt_sole_offsets[f] - walkopt_sole_offsets[e] * b[0]) / det;
    }
}

int main(int argc, char **argv) {
    walkopt_loop_config cfg, bad;
    walkopt_loop_record rec;
    double sole[2 * WALKOPT_V];
    int i, refused = 0;
    if (argc != 5) {
        fprintf(stderr, "usage: %s PUSH_SAMPLE PUSH_INDEX DVX DVY\n", argv[0]);
        return 2;
    }
    sole_vertices(sole);
    for (i = 0; i < 3; ++i) {
        cfg.feet[0][i] = walkopt_reference[0][i];
        cfg.feet[1][i] = walkopt_reference[1][i];
        cfg.com_x[i] = cfg.com_y[i] = 0.0;
    }
    cfg.com_x[0] = (cfg.feet[0][0] + cfg.feet[1][0]) / 2;
    cfg.com_y[0] = (cfg.feet[0][1] + cfg.feet[1][1]) / 2;
    cfg.swing[0] = cfg.feet[0][0];
    cfg.swing[1] = cfg.feet[0][1];
    cfg.reference = &walkopt_reference[0][0];
    cfg.n_reference = WALKOPT_N_REFERENCE;
    cfg.n_sub = SUB;
    cfg.fall_distance = 0.5;
    cfg.push_sample = atoi(argv[1]);
    cfg.push_index = atoi(argv[2]);
    cfg.push_offset = cfg.push_index * (WALKOPT_T / SUB);
    cfg.push_dv[0] = atof(argv[3]);
    cfg.push_dv[1] = atof(argv[4]);
    cfg.judge = 0;
    cfg.sole = sole;
    cfg.sole_tolerance = 1e-9;
    cfg.check_sample = -1;
    cfg.check_com[0] = cfg.check_com[1] = 0.0;
    cfg.return_tolerance = 0.1;
    rec.fine_capacity = FINE;
    rec.states = states;
    rec.jerks = jerks;
    rec.planned = planned;
    rec.solve_time = solve_time;
    rec.fine_time = fine_time;
    rec.fine_com = fine_com;
    rec.fine_swing = fine_swing;
    rec.fine_step = fine_step;
    if (walkopt_loop_start(&cfg, &st, &rec) != WALKOPT_OK) return 1;
    if (walkopt_loop_run(&cfg, &st, WALKOPT_TICKS, &rec) != WALKOPT_OK) return 1;
    printf("ticks %d fine %d landed %d failure %d diverged %d\n", st.n_ticks, st.n_fine,
           st.n_landed, st.failure_sample, st.diverged_sample);
    cfg.judge = 1;
    if (walkopt_loop_start(&cfg, &st, NULL) != WALKOPT_OK) return 1;
    if (walkopt_loop_run(&cfg, &st, cfg.push_sample, NULL) != WALKOPT_OK) return 1;
    before = st; /* the state holds no pointers: the copy resumes on its own */
    if (walkopt_loop_run(&cfg, &before, WALKOPT_TICKS, NULL) != WALKOPT_OK) return 1;
    printf("event %d time %.6f value %.9f\n", before.event, before.event_time, before.event_value);
    bad = cfg;
    bad.n_sub = 0;
    refused += walkopt_loop_start(&bad, &st, NULL) == WALKOPT_BAD_INPUT;
    bad = cfg;
    bad.push_dv[0] = strtod("nan", NULL);
    refused += walkopt_loop_start(&bad, &st, NULL) == WALKOPT_BAD_INPUT;
    rec.fine_capacity = FINE - 1;
    refused += walkopt_loop_start(&cfg, &st, &rec) == WALKOPT_BAD_INPUT;
    refused += walkopt_loop_run(&cfg, &st, WALKOPT_TICKS + 1, NULL) == WALKOPT_BAD_INPUT;
    refused += walkopt_loop_start(NULL, &st, NULL) == WALKOPT_BAD_INPUT;
    return refused == 5 ? 0 : 1;
}
