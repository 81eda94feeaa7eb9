/*
 * wqp: a small dense QP solver for walkopt's MPC, in plain C99, no heap, no global state.
 *
 *     minimise 1/2 x'Hx + g'x   subject to   lb <= A x <= ub
 *
 * H is given by J = L^-T, the inverse transpose of its Cholesky factor (H = L L', H^-1 = J J'; H
 * is constant in the MPC: J is computed once, at generation). Products by H^-1 are two triangular
 * products, J (J' b): as accurate as triangular solves, where an explicit H^-1 loses digits when g
 * is large (H^-1 (N lambda - g) then cancels), and without the solves' chains of dependences.
 * The method is the dual active-set method of Goldfarb and Idnani (1983) written on the dual
 * (Gram) matrix G = A H^-1 A': it starts from the unconstrained minimiser x_u = -H^-1 g, adds
 * the most violated constraint, and keeps the working set's multipliers non-negative (partial
 * steps drop constraints). The working set W is kept as the Cholesky factor R'R = G_WW, updated
 * by one column per addition and by Givens rotations per drop; the primal point is never formed
 * during the iterations: a row's value is a'x = a'x_u + G_(row,W) lambda_W, computed only for the
 * rows looked at. When G is given (dense or by sparse rows; the MPC prepares it for each gait
 * phase at generation) an iteration costs O(|W|^2 + m); without it, each added row costs one
 * product by H^-1 and one by A. The sparsity of A (sparse rows) and of J (the end of each row)
 * can be given too.
 * A warm-start list (e.g. the previous tick's active set, shifted by one sample) is tried first,
 * which leaves the method unchanged: any violated constraint may be chosen at each step. At the
 * end the multipliers are recomputed from the final factorisation (one solve with R'R).
 *
 * Each two-sided row i gives two one-sided constraints, numbered 2i (a_i'x >= lb_i) and 2i+1
 * (-a_i'x >= -ub_i); infinite bounds are skipped. Rows with lb_i == ub_i are equality rows: they
 * enter the working set first, their multiplier (of constraint 2i) has either sign, and they are
 * never dropped.
 *
 * Memory: the caller owns every buffer. wqp_work holds sizes, settings and results only (no
 * pointers): a workspace and its buffers may be copied and the copy used independently.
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

/* Largest n and m accepted (keeps every size below 2^31 in the buffers' arithmetic). */
#define WQP_MAX_SIZE 10000

/* Doubles and ints of the buffers for n variables and m rows (constant expressions). */
#define WQP_DOUBLES(n, m) ((n) * ((n) + 1) + ((n) + 1) * (m) + 5 * (n) + 3 * (m))
#define WQP_INTS(n, m) (2 * (n) + 2 * (m) + 1)

typedef struct {
    int n;              /* variables */
    int m;              /* two-sided rows */
    const double *J;    /* n*n row-major, upper triangular: J = L^-T for H = L L' */
    const double *g;    /* n */
    const double *A;    /* m*n row-major */
    const double *lb;
    const double *ub;   /* m each; +-INFINITY allowed; lb == ub: an equality row */
    const double *G;    /* m*m row-major A H^-1 A' (for this A), or NULL: computed as needed */
    /* Optional structure, NULL for dense. A by sparse rows (rows may be shared between
     * problems): row i's nonzeros are entries A_row[2i] .. A_row[2i+1]-1 of A_col (columns,
     * increasing within a row) and A_val; when given, A is not read (it may be NULL). */
    const int *A_row, *A_col;
    const double *A_val;
    /* J_end (n): row i of J is zero from column J_end[i] (> i) on, e.g. for a block-diagonal H. */
    const int *J_end;
    /* Or, when G is NULL, G by sparse rows (rows may be shared between problems): row i's
     * nonzeros are entries G_row[2i] .. G_row[2i+1]-1 of G_col (columns) and G_val. */
    const int *G_row, *G_col;
    const double *G_val;
    /* row_scale (m), optional: the weight of row i's violation when the row to add is chosen
     * (default 1/sqrt(G_ii) with a dense G, else 1/|a_i|); any positive weights are exact. */
    const double *row_scale;
} wqp_qp;

typedef struct {
    int n, m;
    int max_iter;   /* bound on the iterations (additions + drops) */
    double tol;     /* a constraint is violated below -tol (1 + |bound|) */
    /* results of the last solve; the working set is in the buffers (wqp_active, wqp_lambda) */
    int iterations;
    int n_active;
} wqp_work;

/* Doubles and ints the caller must provide for n variables and m rows; 0 for bad sizes. */
size_t wqp_doubles(int n, int m);
size_t wqp_ints(int n, int m);

/* Set sizes and default settings. Returns WQP_BAD_INPUT on null or bad sizes. */
int wqp_init(wqp_work *w, int n, int m);

/* Solve with the caller's buffers (wqp_doubles(n, m) doubles, wqp_ints(n, m) ints, not shared
 * between solves that run at the same time); x (n) receives the solution (or the last iterate
 * with a non-zero status). warm: n_warm constraint numbers to try first (may be NULL).
 * Returns a WQP_* status; on WQP_BAD_INPUT nothing is written to x. */
int wqp_solve(const wqp_qp *qp, wqp_work *w, double *doubles, int *ints, const int *warm,
              int n_warm, double *x);

/* The working set of the last solve (w->n_active entries: constraint numbers, in order) and
 * its multipliers (>= 0; equality rows' of either sign), as stored in the buffers. */
const int *wqp_active(const int *ints);
const double *wqp_lambda(const double *doubles);

#ifdef __cplusplus
}
#endif

#endif
