/*
 * walkopt_nmpc: the nonlinear walking MPC of walkopt (footstep positions *and* orientations theta
 * free), generated as dependency-free C99. One call per sampling period T.
 *
 *   walkopt_nmpc_workspace ws;              // caller-owned; no heap, no global state
 *   walkopt_nmpc_init(&ws, NULL);           // default settings: converged SQP
 *   status = walkopt_nmpc_step(&ws, &in, &out);
 *
 * The NLP  min f(w; p)  s.t.  lbg(p) <= g(w; p) <= ubg(p),  w = (X''', X^f, Y''', Y^f, theta),
 * comes from CasADi's code generator (walkopt_nlp.c: f, its gradient, g, its Jacobian and the
 * bounds), applied to the same symbolic formulation the Python nonlinear MPC solves, user
 * constraint sets included. The tick's parameters p are those of the linear MPC
 * (walkopt_lmpc_parameters). Each SQP iteration solves, with wqp (codegen/solver/wqp.h),
 *
 *     min 1/2 d'Hd + grad f(w)'d   s.t.   lbg - g(w) <= (dg/dw)(w) d <= ubg - g(w)
 *
 * with H the Hessian of the cost, which is constant, so J = L^-T of H = L L' is a table; the
 * constraints' curvature is added in the yaws' rows and columns (where cos/sin(theta) put it),
 * from the QP's multipliers after each QP: by block elimination only J's last M columns change
 * (an M x M Schur complement is factorised; when it is not positive definite enough the cost's H
 * alone is used). The jerks' and positions' block of H stays constant. The constraint matrix changes with theta,
 * so wqp forms the columns of A H^-1 A' it needs at run time.
 *
 * Modes (walkopt_nmpc_settings.mode):
 * - WALKOPT_NMPC_RTI: real-time iteration, one QP per tick from the previous solution shifted by
 *   one sample, full step. A tick with no previous solution to shift (the first, or one N
 *   samples or more after the last solved tick) is solved as in the converged mode.
 * - WALKOPT_NMPC_CONVERGED: SQP until the step's largest entry is <= tol, with a backtracking
 *   line search on the l1 merit function f + mu * sum of row violations (Armijo), at most
 *   max_iter QPs.
 *
 * Status codes, input checks and fallback are those of walkopt_lmpc.h (WALKOPT_OK, ...).
 * The workspace holds no pointers: it may be copied and the copy stepped independently.
 */
#ifndef WALKOPT_NMPC_H
#define WALKOPT_NMPC_H

#include "walkopt_lmpc.h"
#include "walkopt_nlp_tables.h"

#ifdef __cplusplus
extern "C" {
#endif

#define WALKOPT_NMPC_RTI 0        /* real-time iteration: one QP per tick */
#define WALKOPT_NMPC_CONVERGED 1  /* SQP to the tolerance, line search */

/* Largest max_iter accepted. */
#define WALKOPT_NMPC_MAX_ITER 1000

typedef struct {
    int mode;       /* WALKOPT_NMPC_RTI or WALKOPT_NMPC_CONVERGED */
    int max_iter;   /* QPs per tick, 1 ... WALKOPT_NMPC_MAX_ITER (converged mode) */
    double tol;     /* converged when max |d_i| <= tol (finite, > 0) */
} walkopt_nmpc_settings;

typedef struct {
    double jerk[2];                   /* the CoM jerk to apply for T [m/s^3], x and y */
    double footsteps[WALKOPT_M][2];   /* planned footsteps F_{c+1} ... F_{c+M} [m] */
    double theta[WALKOPT_M];          /* their orientations (yaw) [rad] */
    double w[WALKOPT_NL_NW];          /* the whole solution (X''', X^f, Y''', Y^f, theta) */
    int iterations;                   /* SQP iterations (QPs solved) */
    int qp_iterations;                /* wqp iterations, summed over the QPs */
    int fallback;                     /* WALKOPT_FALLBACK_*: what out holds after a failure */
} walkopt_nmpc_output;

typedef struct {
    walkopt_nmpc_settings settings;
    wqp_work qp;
    double qp_doubles[WQP_DOUBLES(WALKOPT_NL_NW, WALKOPT_NL_NG)];
    int qp_ints[WQP_INTS(WALKOPT_NL_NW, WALKOPT_NL_NG)];
    double param[WALKOPT_NP];              /* the tick's parameters */
    double lbg[WALKOPT_NL_NG], ubg[WALKOPT_NL_NG];
    double grad[WALKOPT_NL_NW], g[WALKOPT_NL_NG], f;
    double lb[WALKOPT_NL_NG], ub[WALKOPT_NL_NG];
    double jac[WALKOPT_NL_JAC_NNZ + 1];   /* dg/dw's structural nonzeros, by row */
    double A_val[WALKOPT_NL_JAC_NNZ + 1]; /* and its numeric nonzeros by row (CSR) */
    int A_col[WALKOPT_NL_JAC_NNZ + 1], A_row[2 * WALKOPT_NL_NG];
    double J[WALKOPT_NL_NW * WALKOPT_NL_NW]; /* L^-T of the QPs' Hessian: the table's, the yaws'
                                                 block with the constraints' curvature */
    double y[WALKOPT_NL_NG];              /* the last QP's row multipliers */
    int J_end[WALKOPT_NL_NW];             /* end of each row's nonzeros in J */
    double casadi_w[WALKOPT_NL_CASADI_W + 1];
    long long casadi_iw[WALKOPT_NL_CASADI_IW + 1];
    int warm[WALKOPT_NL_NW];
    int n_warm;
    int last_sample, last_landed;     /* of the last solution (-1: none) */
    double last_w[WALKOPT_NL_NW];
    double w[WALKOPT_NL_NW], d[WALKOPT_NL_NW], trial[WALKOPT_NL_NW], g_trial[WALKOPT_NL_NG];
} walkopt_nmpc_workspace;

/* Prepare a workspace with settings (NULL: converged mode, WALKOPT_NL_MAX_ITER QPs, tolerance
 * WALKOPT_NL_TOL, the configuration's). WALKOPT_BAD_INPUT for a null workspace or settings
 * outside their ranges. */
int walkopt_nmpc_init(walkopt_nmpc_workspace *ws, const walkopt_nmpc_settings *settings);

/* One tick. Inputs as walkopt_lmpc_step's (the landed feet's yaws are used). On
 * WALKOPT_INFEASIBLE / WALKOPT_MAX_ITER, out holds a defined command: the last solution shifted
 * to this sample (out->fallback = WALKOPT_FALLBACK_SHIFTED) or, with none, zero jerk and the
 * reference footsteps and yaws (WALKOPT_FALLBACK_REFERENCE). On WALKOPT_BAD_INPUT nothing in out
 * is written. */
int walkopt_nmpc_step(walkopt_nmpc_workspace *ws, const walkopt_lmpc_input *in,
                      walkopt_nmpc_output *out);

/* sizeof(walkopt_nmpc_workspace), for callers that allocate it themselves (e.g. Python). */
unsigned long walkopt_nmpc_workspace_size(void);

#ifdef __cplusplus
}
#endif

#endif
