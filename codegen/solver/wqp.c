/* wqp: Goldfarb-Idnani dual active set on the Gram matrix, for small dense QPs. See wqp.h. */
#include "wqp.h"

#include <math.h>

/* A working-set column slot holds, for constraint c of row r and sign s (+1 lower, -1 upper),
 * s G(:, r): the change of every row value a_i'x per unit of c's multiplier. */

typedef struct {
    const wqp_qp *qp;
    wqp_work *w;
    int n, m;
    double *lambda; /* n: multipliers, by working-set position */
    double *R;      /* n x (n + 1), column-major: R'R = G_WW (upper triangular), column q: scratch */
    double *W;      /* (n + 1) x m: column slots */
    double *xu;     /* n: -H^-1 g */
    double *s0;     /* m: A xu */
    double *ax;     /* m: row values during a scan */
    double *scale;  /* m: 1 / norm of each row, for choosing the most violated */
    double *r, *h, *v; /* n each: scratch */
    int *active;    /* n: constraint numbers, by position */
    int *slot;      /* n + 1: column slot of each position (and of the candidate at n_active) */
    int *inW;       /* m: 1 when a side of the row is in the working set, 2 redundant equality */
    int *cand;      /* m: violated constraints of the last full scan, tried before the next one */
    int n_cand, next_cand;
} ctx;

size_t wqp_doubles(int n, int m) {
    if (n < 1 || m < 0 || n > WQP_MAX_SIZE || m > WQP_MAX_SIZE) return 0;
    return (size_t)WQP_DOUBLES((size_t)n, (size_t)m);
}

size_t wqp_ints(int n, int m) {
    if (n < 1 || m < 0 || n > WQP_MAX_SIZE || m > WQP_MAX_SIZE) return 0;
    return (size_t)WQP_INTS((size_t)n, (size_t)m);
}

int wqp_init(wqp_work *w, int n, int m) {
    if (w == NULL || wqp_doubles(n, m) == 0) return WQP_BAD_INPUT;
    w->n = n;
    w->m = m;
    w->max_iter = 10 * (n + 2 * m) + 10;
    w->tol = 1e-12;
    w->iterations = 0;
    w->n_active = 0;
    return WQP_SOLVED;
}

const int *wqp_active(const int *ints) { return ints; }
const double *wqp_lambda(const double *doubles) { return doubles; }

static void lay_out(ctx *c, double *d, int *iw) {
    const size_t n = (size_t)c->n, m = (size_t)c->m;
    c->lambda = d;
    c->R = c->lambda + n;
    c->W = c->R + n * (n + 1);
    c->xu = c->W + (n + 1) * m;
    c->s0 = c->xu + n;
    c->ax = c->s0 + m;
    c->scale = c->ax + m;
    c->r = c->scale + m;
    c->h = c->r + n;
    c->v = c->h + n;
    c->active = iw;
    c->slot = c->active + n;
    c->inW = c->slot + n + 1;
    c->cand = c->inW + m;
}

/* Four partial sums: independent chains the compiler can pipeline (or vectorise). */
static inline double dot(const double *a, const double *b, int n) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        s0 += a[i] * b[i];
        s1 += a[i + 1] * b[i + 1];
        s2 += a[i + 2] * b[i + 2];
        s3 += a[i + 3] * b[i + 3];
    }
    for (; i < n; ++i) s0 += a[i] * b[i];
    return (s0 + s2) + (s1 + s3);
}

/* y += alpha x */
static inline void axpy(double *restrict y, double alpha, const double *restrict x, int n) {
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        y[i] += alpha * x[i];
        y[i + 1] += alpha * x[i + 1];
        y[i + 2] += alpha * x[i + 2];
        y[i + 3] += alpha * x[i + 3];
    }
    for (; i < n; ++i) y[i] += alpha * x[i];
}

/* a_row' v */
static inline double row_dot(const wqp_qp *qp, int row, const double *v) {
    if (qp->A_row != NULL) {
        double s = 0.0;
        int k;
        for (k = qp->A_row[2 * row]; k < qp->A_row[2 * row + 1]; ++k) s += qp->A_val[k] * v[qp->A_col[k]];
        return s;
    }
    return dot(qp->A + (size_t)row * (size_t)qp->n, v, qp->n);
}

/* y += alpha a_row */
static inline void row_axpy(const wqp_qp *qp, int row, double alpha, double *y) {
    if (qp->A_row != NULL) {
        int k;
        for (k = qp->A_row[2 * row]; k < qp->A_row[2 * row + 1]; ++k) y[qp->A_col[k]] += alpha * qp->A_val[k];
    } else {
        axpy(y, alpha, qp->A + (size_t)row * (size_t)qp->n, qp->n);
    }
}

static double *col(const ctx *c, int slot) { return c->W + (size_t)slot * (size_t)c->m; }

static double sign_of(int con) { return (con & 1) ? -1.0 : 1.0; }

static double bound_of(const wqp_qp *qp, int con) {
    return (con & 1) ? -qp->ub[con >> 1] : qp->lb[con >> 1];
}

/* y = H^-1 b = J (J' b), by contiguous rows of J up to their end (t: scratch, not b or y). */
static void hinv_times(const ctx *c, const double *b, double *t, double *y) {
    const int n = c->n, *end = c->qp->J_end;
    const double *J = c->qp->J;
    int i;
    for (i = 0; i < n; ++i) t[i] = 0.0;
    for (i = 0; i < n; ++i) /* t = J' b = sum_i b_i J(i, :) */
        if (b[i] != 0.0) axpy(t + i, b[i], J + (size_t)i * (size_t)n + i, (end ? end[i] : n) - i);
    for (i = 0; i < n; ++i) y[i] = dot(J + (size_t)i * (size_t)n + i, t + i, (end ? end[i] : n) - i);
}

/* Slot s := sign G(:, row) of constraint con, from the tables or as A (H^-1 a_row). Returns
 * WQP_BAD_INPUT for a sparse row of G with a column out of range. */
static int fill_column(const ctx *c, int con, int s) {
    const wqp_qp *qp = c->qp;
    const int n = c->n, m = c->m, row = con >> 1;
    const double sg = sign_of(con);
    double *out = col(c, s);
    int i;
    if (qp->G != NULL) {
        const double *gr = qp->G + (size_t)row * (size_t)m;
        for (i = 0; i < m; ++i) out[i] = sg * gr[i];
    } else if (qp->G_row != NULL) {
        int k;
        for (i = 0; i < m; ++i) out[i] = 0.0;
        for (k = qp->G_row[2 * row]; k < qp->G_row[2 * row + 1]; ++k) {
            const int j = qp->G_col[k];
            if (j < 0 || j >= m) return WQP_BAD_INPUT;
            out[j] = sg * qp->G_val[k];
        }
    } else {
        int lo = n, hi = 0;
        for (i = 0; i < n; ++i) c->v[i] = 0.0;
        row_axpy(qp, row, 1.0, c->v);
        hinv_times(c, c->v, c->r, c->h);
        for (i = 0; i < n; ++i) /* h = 0 outside columns lo .. hi-1 */
            if (c->h[i] != 0.0) {
                if (i < lo) lo = i;
                hi = i + 1;
            }
        for (i = 0; i < m; ++i) {
            /* CSR rows with sorted columns: a row whose columns miss lo .. hi-1 gives 0 */
            if (qp->A_row != NULL) {
                const int a = qp->A_row[2 * i], b = qp->A_row[2 * i + 1];
                if (a == b || qp->A_col[b - 1] < lo || qp->A_col[a] >= hi) {
                    out[i] = 0.0;
                    continue;
                }
            }
            out[i] = sg * row_dot(qp, i, c->h);
        }
    }
    return WQP_SOLVED;
}

/* a_row'x for the multipliers of the working set. */
static double row_value(const ctx *c, int row) {
    const int q = c->w->n_active;
    double s = c->s0[row];
    int j;
    for (j = 0; j < q; ++j) s += c->lambda[j] * col(c, c->slot[j])[row];
    return s;
}

/* Remove position l from the working set: shift, then re-triangularise R by Givens rotations. */
static void drop(ctx *c, int l) {
    const int n = c->n, q = c->w->n_active;
    double *R = c->R;
    const int freed = c->slot[l];
    int i, j, k;
    c->inW[c->active[l] >> 1] = 0;
    for (j = l; j < q - 1; ++j) {
        c->active[j] = c->active[j + 1];
        c->lambda[j] = c->lambda[j + 1];
    }
    for (j = l; j < q; ++j) c->slot[j] = c->slot[j + 1]; /* the candidate's slot moves down */
    c->slot[q] = freed;
    for (k = l; k < q - 1; ++k) { /* column k := column k + 1 (rows 0 .. k + 1) */
        double *dst = R + (size_t)k * (size_t)n;
        const double *src = dst + n;
        for (i = 0; i <= k + 1; ++i) dst[i] = src[i];
    }
    for (j = l; j < q - 1; ++j) {
        double *cj = R + (size_t)j * (size_t)n;
        const double a = cj[j], b = cj[j + 1], hh = sqrt(a * a + b * b);
        const double cs = hh > 0.0 ? a / hh : 1.0, sn = hh > 0.0 ? b / hh : 0.0;
        cj[j] = hh;
        cj[j + 1] = 0.0;
        for (k = j + 1; k < q - 1; ++k) {
            double *ck = R + (size_t)k * (size_t)n;
            const double x = ck[j], y = ck[j + 1];
            ck[j] = cs * x + sn * y;
            ck[j + 1] = -sn * x + cs * y;
        }
    }
    c->w->n_active = q - 1;
}

#define ADDED 0
#define SKIPPED -1 /* a redundant equality row */

/* Goldfarb-Idnani steps for the violated constraint p until it is added (ADDED) or proved
 * redundant (equality rows only: SKIPPED); else WQP_INFEASIBLE or WQP_MAX_ITER. */
static int add(ctx *c, int p, int equality) {
    const int n = c->n, row_p = p >> 1;
    const double sg_p = sign_of(p), b_p = bound_of(c->qp, p);
    double up = 0.0, Gpp;
    wqp_work *w = c->w;
    if (fill_column(c, p, c->slot[w->n_active]) != WQP_SOLVED) return WQP_BAD_INPUT;
    Gpp = sg_p * col(c, c->slot[w->n_active])[row_p];
    for (;;) {
        const int q = w->n_active;
        const double *cp = col(c, c->slot[q]);
        double *Rq = c->R + (size_t)q * (size_t)n, *r = c->r;
        double rho2 = Gpp, t1 = INFINITY, t2 = INFINITY, t, sp;
        int i, j, l = -1;
        if (++w->iterations > w->max_iter) return WQP_MAX_ITER;
        /* R' u = G_Wp (u into column q of R), rho2 = G_pp - u'u: the Schur complement */
        for (j = 0; j < q; ++j) {
            const double *Rj = c->R + (size_t)j * (size_t)n;
            const double s = sign_of(c->active[j]) * cp[c->active[j] >> 1] - dot(Rj, Rq, j);
            Rq[j] = s / Rj[j];
            rho2 -= Rq[j] * Rq[j];
        }
        /* r = R^-1 u = G_WW^-1 G_Wp: the multipliers' change per unit of p's */
        for (j = 0; j < q; ++j) r[j] = Rq[j];
        for (j = q - 1; j >= 0; --j) {
            const double *Rj = c->R + (size_t)j * (size_t)n;
            r[j] /= Rj[j];
            for (i = 0; i < j; ++i) r[i] -= Rj[i] * r[j];
        }
        for (j = 0; j < q; ++j) {
            const int con = c->active[j];
            if (r[j] > 0.0 && c->qp->lb[con >> 1] != c->qp->ub[con >> 1] && c->lambda[j] / r[j] < t1) {
                t1 = c->lambda[j] / r[j];
                l = j;
            }
        }
        sp = sg_p * (row_value(c, row_p) + up * cp[row_p]) - b_p; /* up: p's multiplier so far */
        /* rho2 = 0 when n_p depends on the working set: only a dual step is possible */
        if (q < n && rho2 > 1e-12 * Gpp) {
            t2 = -sp / rho2;
        } else if (equality) {
            if (fabs(sp) <= w->tol * (1.0 + fabs(b_p))) return SKIPPED;
            return WQP_INFEASIBLE; /* equality rows only in the working set: no dual step */
        }
        t = t1 < t2 ? t1 : t2;
        if (!isfinite(t)) return WQP_INFEASIBLE;
        for (j = 0; j < q; ++j) c->lambda[j] -= t * r[j];
        up += t;
        if (t2 <= t1) {
            Rq[q] = sqrt(rho2);
            c->active[q] = p;
            c->lambda[q] = up;
            c->inW[row_p] = 1;
            w->n_active = q + 1;
            return ADDED;
        }
        drop(c, l);
    }
}

/* The violated constraint to add: the first violated one of the warm list, else the most
 * violated (scaled by the row's norm). Returns -1 when x is feasible. */
static int choose(ctx *c, const int *warm, int n_warm, int *next_warm) {
    const wqp_qp *qp = c->qp;
    const int m = c->m, q = c->w->n_active;
    const double tol = c->w->tol;
    int best = -1, con, i, j;
    double worst = 0.0;
    while (*next_warm < n_warm) {
        double b;
        con = warm[(*next_warm)++];
        if (con < 0 || con >= 2 * m || c->inW[con >> 1]) continue;
        b = bound_of(qp, con);
        if (!isfinite(b)) continue;
        if (sign_of(con) * row_value(c, con >> 1) - b < -tol * (1.0 + fabs(b))) return con;
    }
    while (c->next_cand < c->n_cand) { /* the last scan's other violated rows, O(|W|) each */
        double b;
        con = c->cand[c->next_cand++];
        if (c->inW[con >> 1]) continue;
        b = bound_of(qp, con);
        if (sign_of(con) * row_value(c, con >> 1) - b < -tol * (1.0 + fabs(b))) return con;
    }
    c->n_cand = c->next_cand = 0;
    for (i = 0; i < m; ++i) c->ax[i] = c->s0[i];
    for (j = 0; j < q; ++j) axpy(c->ax, c->lambda[j], col(c, c->slot[j]), m);
    for (i = 0; i < m; ++i) {
        const double lo = qp->lb[i], hi = qp->ub[i], ax = c->ax[i];
        double s;
        if (c->inW[i]) continue;
        s = ax - lo;
        if (s < -tol * (1.0 + fabs(lo))) {
            c->cand[c->n_cand++] = 2 * i;
            if (s * c->scale[i] < worst) {
                worst = s * c->scale[i];
                best = 2 * i;
            }
        }
        s = hi - ax;
        if (s < -tol * (1.0 + fabs(hi))) {
            c->cand[c->n_cand++] = 2 * i + 1;
            if (s * c->scale[i] < worst) {
                worst = s * c->scale[i];
                best = 2 * i + 1;
            }
        }
    }
    return best;
}

/* x = xu + H^-1 (sum_j lambda_j n_j), the multipliers first recomputed from G_WW lambda = b_W -
 * N_W' xu with the final factor (the iterations' rounding does not accumulate). */
static void primal(ctx *c, double *x, int refine) {
    const int n = c->n, q = c->w->n_active;
    double *lam = c->lambda;
    int i, j;
    if (refine) {
        for (j = 0; j < q; ++j) { /* R' y = b */
            const int con = c->active[j];
            const double *Rj = c->R + (size_t)j * (size_t)n;
            lam[j] = (bound_of(c->qp, con) - sign_of(con) * c->s0[con >> 1] - dot(Rj, lam, j)) / Rj[j];
        }
        for (j = q - 1; j >= 0; --j) { /* R lambda = y */
            const double *Rj = c->R + (size_t)j * (size_t)n;
            lam[j] /= Rj[j];
            for (i = 0; i < j; ++i) lam[i] -= Rj[i] * lam[j];
        }
    }
    for (i = 0; i < n; ++i) c->v[i] = 0.0;
    for (j = 0; j < q; ++j) row_axpy(c->qp, c->active[j] >> 1, sign_of(c->active[j]) * lam[j], c->v);
    hinv_times(c, c->v, c->h, x);
    for (i = 0; i < n; ++i) x[i] += c->xu[i];
}

int wqp_solve(const wqp_qp *qp, wqp_work *w, double *doubles, int *ints, const int *warm,
              int n_warm, double *x) {
    ctx c;
    int n, m, i, next_warm = 0, status = WQP_SOLVED;
    if (qp == NULL || w == NULL || doubles == NULL || ints == NULL || x == NULL) return WQP_BAD_INPUT;
    if (qp->n != w->n || qp->m != w->m || wqp_doubles(qp->n, qp->m) == 0) return WQP_BAD_INPUT;
    if (qp->J == NULL || qp->g == NULL || (qp->m > 0 && (qp->lb == NULL || qp->ub == NULL)))
        return WQP_BAD_INPUT;
    n = qp->n;
    m = qp->m;
    if (qp->A_row != NULL) {
        if (qp->A_col == NULL || qp->A_val == NULL) return WQP_BAD_INPUT;
        for (i = 0; i < m; ++i) {
            int k;
            if (qp->A_row[2 * i] < 0 || qp->A_row[2 * i + 1] < qp->A_row[2 * i]) return WQP_BAD_INPUT;
            for (k = qp->A_row[2 * i]; k < qp->A_row[2 * i + 1]; ++k)
                if (qp->A_col[k] < (k > qp->A_row[2 * i] ? qp->A_col[k - 1] + 1 : 0) || qp->A_col[k] >= n)
                    return WQP_BAD_INPUT;
        }
    } else if (m > 0 && qp->A == NULL) {
        return WQP_BAD_INPUT;
    }
    if (qp->G == NULL && qp->G_row != NULL) {
        if (qp->G_col == NULL || qp->G_val == NULL) return WQP_BAD_INPUT;
        for (i = 0; i < m; ++i)
            if (qp->G_row[2 * i] < 0 || qp->G_row[2 * i + 1] < qp->G_row[2 * i]) return WQP_BAD_INPUT;
    }
    if (qp->J_end != NULL) {
        for (i = 0; i < n; ++i)
            if (qp->J_end[i] <= i || qp->J_end[i] > n) return WQP_BAD_INPUT;
    }
    for (i = 0; i < n; ++i) {
        const double jii = qp->J[(size_t)i * (size_t)n + (size_t)i];
        if (!(jii > 0.0) || !isfinite(jii) || !isfinite(qp->g[i])) return WQP_BAD_INPUT;
    }
    for (i = 0; i < m; ++i) {
        const double lo = qp->lb[i], hi = qp->ub[i];
        if (isnan(lo) || isnan(hi) || lo > hi || (lo == hi && !isfinite(lo))) return WQP_BAD_INPUT;
    }
    c.qp = qp;
    c.w = w;
    c.n = n;
    c.m = m;
    lay_out(&c, doubles, ints);
    w->n_active = 0;
    w->iterations = 0;
    for (i = 0; i <= n; ++i) c.slot[i] = i;
    c.n_cand = c.next_cand = 0;
    for (i = 0; i < m; ++i) {
        double s;
        c.inW[i] = 0;
        if (qp->row_scale != NULL) {
            if (!(qp->row_scale[i] > 0.0) || !isfinite(qp->row_scale[i])) return WQP_BAD_INPUT;
            c.scale[i] = qp->row_scale[i];
            continue;
        }
        if (qp->G != NULL) {
            s = qp->G[(size_t)i * (size_t)m + (size_t)i];
        } else if (qp->A_row != NULL) {
            int k;
            s = 0.0;
            for (k = qp->A_row[2 * i]; k < qp->A_row[2 * i + 1]; ++k) s += qp->A_val[k] * qp->A_val[k];
        } else {
            const double *a = qp->A + (size_t)i * (size_t)n;
            s = dot(a, a, n);
        }
        c.scale[i] = s > 0.0 ? 1.0 / sqrt(s) : 1.0;
    }
    /* xu = -H^-1 g, s0 = A xu */
    hinv_times(&c, qp->g, c.h, c.xu);
    for (i = 0; i < n; ++i) c.xu[i] = -c.xu[i];
    for (i = 0; i < m; ++i) c.s0[i] = row_dot(qp, i, c.xu);
    for (i = 0; i < m && status == WQP_SOLVED; ++i) { /* equality rows first, never dropped */
        if (qp->lb[i] == qp->ub[i]) {
            int s = add(&c, 2 * i, 1);
            if (s == SKIPPED) c.inW[i] = 2;
            else if (s != ADDED) status = s;
        }
    }
    while (status == WQP_SOLVED) {
        const int p = choose(&c, warm, n_warm, &next_warm);
        if (p < 0) break;
        status = add(&c, p, 0);
    }
    if (status == WQP_BAD_INPUT) return status;
    primal(&c, x, status == WQP_SOLVED);
    return status;
}
