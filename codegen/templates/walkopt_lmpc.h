/*
 * walkopt_lmpc: the walking MPC of walkopt (Diedam et al. 2008, adaptive footsteps; or, with
 * footsteps.mode = fixed, Wieber 2006's fixed footsteps: WALKOPT_MF = 0), generated as
 * dependency-free C99. One call per sampling period T.
 *
 *   walkopt_lmpc_workspace ws;              // caller-owned; no heap, no global state
 *   walkopt_lmpc_init(&ws);
 *   status = walkopt_lmpc_step(&ws, &in, &out);
 *
 * The QP data of a tick come from CasADi's code generator (walkopt_qp_data.c), applied to the
 * same casadi.Function the Python MPC solves; the QP is solved by wqp (wqp.c, Goldfarb-Idnani
 * dual active set on the dual matrix G = A H^-1 A': J = L^-T of the constant H = L L' and, per gait
 * phase, A and G precomputed at generation time; warm-started from the previous tick's active
 * set shifted by one sample).
 * Sizes are in walkopt_tables.h.
 *
 * With gait.step_timing = adaptive (WALKOPT_ADAPTIVE_TIMING), a tick that sees the CoM velocity off
 * the last plan's prediction (a push) may move the next touchdown: the candidate touchdowns'
 * layouts are generated tables, each candidate is solved in turn and the lowest full cost wins,
 * as in the Python MPC. out->liftoff / out->touchdown say when the next foot moves.
 *
 * With footsteps.relaxed_weight > 0 (WALKOPT_RELAXED), a detected push switches to the QP of that
 * footstep weight for footsteps.relax_steps touchdowns (its own J and G tables), as in Python.
 *
 * The workspace holds no pointers: it may be copied (struct assignment, memcpy) and the copy
 * stepped independently of the original.
 */
#ifndef WALKOPT_LMPC_H
#define WALKOPT_LMPC_H

#include "walkopt_tables.h"
#include "wqp.h"

/* push detection (the relaxed variant, step timing adaptation) */
#define WALKOPT_DETECT_PUSH (WALKOPT_ADAPTIVE_TIMING || WALKOPT_RELAXED)

#ifdef __cplusplus
extern "C" {
#endif

#define WALKOPT_OK 0          /* solved */
#define WALKOPT_INFEASIBLE 1  /* the QP has no solution: out holds the fallback */
#define WALKOPT_MAX_ITER 2    /* iteration limit: out holds the fallback */

/* out->fallback: the command out holds */
#define WALKOPT_FALLBACK_NONE 0       /* the solution of this tick */
#define WALKOPT_FALLBACK_SHIFTED 1    /* the last solved plan shifted to this sample */
#define WALKOPT_FALLBACK_REFERENCE 2  /* zero jerk and the reference footsteps (no plan to shift) */
#define WALKOPT_BAD_INPUT 3   /* a null pointer, NaN/inf, a sample outside the walk, ...: nothing
                                 in out is written */

typedef struct {
    int sample;               /* k: time in the gait, t = k T (0 <= k < WALKOPT_TICKS) */
    double com_x[3];          /* CoM x: position [m], velocity [m/s], acceleration [m/s^2] */
    double com_y[3];          /* CoM y */
    const double *footsteps;  /* n_landed x 3 (x, y, yaw): the feet that have landed, F_0 ... F_c */
    int n_landed;             /* c + 1; must equal the gait's count at this sample */
    double swing[2];          /* where the foot of the next footstep is now (air or ground) [m] */
    const double *reference;  /* n_reference x 3 (x, y, yaw): the reference footsteps F_0 ...,
                                 steps in place past the stop included (walkopt_reference is the
                                 configuration's); their values may change online, not their count */
    int n_reference;          /* must equal WALKOPT_N_REFERENCE (the generated layouts index its
                                 rows) */
} walkopt_lmpc_input;

typedef struct {
    double jerk[2];                   /* the CoM jerk to apply for T [m/s^3], x and y */
    double footsteps[WALKOPT_M][2];   /* planned footsteps F_{c+1} ... F_{c+M} [m] (the
                                         reference's in the fixed scheme) */
    double u[WALKOPT_NV];             /* the whole solution (X''', X^f, Y''', Y^f; X^f and
                                         Y^f have WALKOPT_MF entries: 0 when fixed) */
    int iterations;                   /* QP iterations (of every touchdown candidate solved) */
    int fallback;                     /* WALKOPT_FALLBACK_*: what out holds after a failure */
    int liftoff, touchdown;           /* samples at which the foot of F_{c+1} lifts off and lands,
                                         under the timing this tick chose (-1: no step left) */
} walkopt_lmpc_output;

typedef struct {
    wqp_work qp;
    double qp_doubles[WQP_DOUBLES(WALKOPT_NV, WALKOPT_NR)];
    int qp_ints[WQP_INTS(WALKOPT_NV, WALKOPT_NR)];
    double param[WALKOPT_NP];         /* the tick's parameters, in the QP data function's order */
    double g[WALKOPT_NV], lba[WALKOPT_NR], uba[WALKOPT_NR];
    double A[WALKOPT_A_NNZ + 1];      /* A's structural nonzeros (when no phase table serves) */
    double A_val[WALKOPT_A_NNZ + 1];  /* and its numeric nonzeros by row (CSR) */
    int A_col[WALKOPT_A_NNZ + 1], A_row[2 * WALKOPT_NR];
    double casadi_w[WALKOPT_CASADI_W + 1];
    long long casadi_iw[WALKOPT_CASADI_IW + 1];
    int warm[WALKOPT_NV];
    int n_warm;
    int last_sample, last_landed;     /* of the last solution (-1: none) */
    double last_u[WALKOPT_NV];
    /* step timing (WALKOPT_ADAPTIVE_TIMING): the nominal timing delayed by `shift` samples, and
     * the footstep re-timed after the push detected at retime_detect, landing at
     * retime_touchdown (-1: none); the CoM velocity predicted for predicted_sample */
    int shift, retime_step, retime_detect, retime_touchdown, predicted_sample;
    int relax_until;                  /* relaxed footstep weight while fewer feet have landed */
    double predicted_velocity[2];
    double cand_param[WALKOPT_NP], cand_u[WALKOPT_NV];  /* a touchdown candidate's tick */
    int cand_warm[WALKOPT_NV], next_warm[WALKOPT_NV];
    double u[WALKOPT_NV];             /* the solver's output, copied to out once checked */
} walkopt_lmpc_workspace;

/* Prepare a workspace; WALKOPT_BAD_INPUT for a null pointer. */
int walkopt_lmpc_init(walkopt_lmpc_workspace *ws);

/* One tick. On WALKOPT_INFEASIBLE / WALKOPT_MAX_ITER, out holds a defined command: the last
 * solution shifted to this sample (out->fallback = WALKOPT_FALLBACK_SHIFTED) or, with none, zero jerk
 * and the reference footsteps (WALKOPT_FALLBACK_REFERENCE). */
int walkopt_lmpc_step(walkopt_lmpc_workspace *ws, const walkopt_lmpc_input *in,
                      walkopt_lmpc_output *out);

/* 1 when `in` is a valid tick at nominal sample kn (in->sample less the samples the timing is
 * delayed by; kn = in->sample at the nominal timing): no null pointer, the sample in the walk,
 * n_reference = WALKOPT_N_REFERENCE, the landed feet those of the gait at kn (or, with step >= 0,
 * the footsteps before that re-timed one), every number finite. What walkopt_lmpc_step and
 * walkopt_nmpc_step check before anything is written. */
int walkopt_lmpc_input_ok(const walkopt_lmpc_input *in, int kn, int step);

/* The tick's QP parameters p (WALKOPT_NP doubles, column-major, in the order of
 * walkopt_qp_data's inputs) at the nominal timing from a checked input (as walkopt_lmpc_step
 * checks it): what walkopt_lmpc_step feeds the QP data. */
void walkopt_lmpc_parameters(const walkopt_lmpc_input *in, double *p);

/* sizeof(walkopt_lmpc_workspace), for callers that allocate it themselves (e.g. Python). */
unsigned long walkopt_lmpc_workspace_size(void);

#ifdef __cplusplus
}
#endif

#endif
