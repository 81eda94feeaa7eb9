/*
 * wqp: a small dense QP solver for walkopt's MPC, in plain C99, no heap, no global state.
 *
 *     minimise 1/2 x'Hx + g'x   subject to   lb <= A x <= ub
 *
 * H is given by its Cholesky factor L (H = L L', computed once: the Hessian (24) of the MPC is
 * constant). The method is the dual active-set method of Goldfarb and Idnani (1983): it starts
 * from the unconstrained minimiser, adds the most violated constraint, and keeps the working
 * set's multipliers non-negative (partial steps drop constraints); the working set is kept as
 * J = L^-T Q and the triangular R of a QR factorisation, updated by Givens rotations. A warm start
 * list (e.g. the previous tick's active set, shifted by one sample) is tried first, which leaves
 * the method unchanged: any violated constraint may be chosen at each step.
 *
 * Each two-sided row i gives two one-sided constraints, numbered 2i (a_i'x >= lb_i) and 2i+1
 * (-a_i'x >= -ub_i); infinite bounds are skipped. Rows with lb_i == ub_i are not supported.
 */
#ifndef WQP_H
#define WQP_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define WQP_SOLVED 0
#define WQP_INFEASIBLE 1
#define WQP_MAX_ITER 2
#define WQP_BAD_INPUT 3

typedef struct {
    int n;           /* variables */
    int m;           /* two-sided rows */
    const double *L; /* n*n row-major, lower-triangular Cholesky factor of H */
    const double *Jinit; /* n*n row-major L^-T precomputed for a constant H, or NULL */
    const double *g; /* n */
    const double *A; /* m*n row-major */
    const double *lb;
    const double *ub; /* m each; +-INFINITY allowed */
} wqp_qp;

typedef struct {
    int n, m;
    int max_iter;   /* bound on the iterations (additions + drops) */
    double tol;     /* a constraint is violated below -tol (1 + |bound|) */
    /* results of the last solve */
    int iterations;
    int n_active;
    int *active;    /* n: constraint numbers of the working set, in order */
    double *lambda; /* n: their multipliers (>= 0) */
    /* scratch, set by wqp_init */
    double *J, *R, *d, *z, *r, *rownorm;
} wqp_work;

/* Doubles and ints the caller must provide to wqp_init for n variables and m rows. */
size_t wqp_doubles(int n, int m);
size_t wqp_ints(int n, int m);

/* Lay the workspace out in the caller's buffers. Returns WQP_BAD_INPUT on null or bad sizes. */
int wqp_init(wqp_work *w, int n, int m, double *doubles, int *ints);

/* Solve; x (n) receives the solution (or the last iterate with a non-zero status).
 * warm: n_warm constraint numbers to try first (may be NULL). Returns a WQP_* status. */
int wqp_solve(const wqp_qp *qp, wqp_work *w, const int *warm, int n_warm, double *x);

#ifdef __cplusplus
}
#endif

#endif
