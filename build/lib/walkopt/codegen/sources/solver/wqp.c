/* wqp: Goldfarb-Idnani dual active set for small dense QPs. See wqp.h. */
#include "wqp.h"

#include <math.h>

#define AT(M, i, j, n) ((M)[(size_t)(i) * (size_t)(n) + (size_t)(j)])

size_t wqp_doubles(int n, int m) {
    return 2 * (size_t)n * (size_t)n + 4 * (size_t)n + (size_t)m + (size_t)n;
}

size_t wqp_ints(int n, int m) {
    (void)m;
    return (size_t)n;
}

int wqp_init(wqp_work *w, int n, int m, double *doubles, int *ints) {
    if (w == NULL || doubles == NULL || ints == NULL || n < 1 || m < 0) return WQP_BAD_INPUT;
    w->n = n;
    w->m = m;
    w->max_iter = 10 * (n + 2 * m) + 10;
    w->tol = 1e-12;
    w->iterations = 0;
    w->n_active = 0;
    w->active = ints;
    w->J = doubles;
    w->R = w->J + (size_t)n * (size_t)n;
    w->d = w->R + (size_t)n * (size_t)n;
    w->z = w->d + n;
    w->r = w->z + n;
    w->lambda = w->r + n;
    w->rownorm = w->lambda + n;
    return WQP_SOLVED;
}

/* Normal and bound of one-sided constraint c: n'x >= b. */
static double normal_dot(const wqp_qp *qp, int c, const double *v) {
    const double *a = qp->A + (size_t)(c / 2) * (size_t)qp->n;
    double s = 0.0;
    int j;
    for (j = 0; j < qp->n; ++j) s += a[j] * v[j];
    return (c % 2) ? -s : s;
}

static double bound_of(const wqp_qp *qp, int c) {
    return (c % 2) ? -qp->ub[c / 2] : qp->lb[c / 2];
}

/* d = J' n_c */
static void project(const wqp_qp *qp, wqp_work *w, int c) {
    int n = qp->n, i, k;
    const double *a = qp->A + (size_t)(c / 2) * (size_t)n;
    double sign = (c % 2) ? -1.0 : 1.0;
    for (k = 0; k < n; ++k) w->d[k] = 0.0;
    for (i = 0; i < n; ++i) {
        double ai = sign * a[i];
        if (ai == 0.0) continue;
        for (k = 0; k < n; ++k) w->d[k] += AT(w->J, i, k, n) * ai;
    }
}

static void givens(double a, double b, double *c, double *s) {
    double h = hypot(a, b);
    if (h == 0.0) {
        *c = 1.0;
        *s = 0.0;
    } else {
        *c = a / h;
        *s = b / h;
    }
}

/* Rotate columns j, k of J by (c, s). */
static void rotate_J(wqp_work *w, int j, int k, double c, double s) {
    int n = w->n, i;
    for (i = 0; i < n; ++i) {
        double a = AT(w->J, i, j, n), b = AT(w->J, i, k, n);
        AT(w->J, i, j, n) = c * a + s * b;
        AT(w->J, i, k, n) = -s * a + c * b;
    }
}

/* Append the constraint whose projection is in d: zero d[q+1..n-1] by rotations, R(:,q) = d. */
static void add_column(wqp_work *w) {
    int n = w->n, q = w->n_active, j, i;
    for (j = n - 1; j > q; --j) {
        double c, s;
        if (w->d[j] == 0.0) continue;
        givens(w->d[j - 1], w->d[j], &c, &s);
        w->d[j - 1] = c * w->d[j - 1] + s * w->d[j];
        w->d[j] = 0.0;
        rotate_J(w, j - 1, j, c, s);
    }
    for (i = 0; i <= q; ++i) AT(w->R, i, q, n) = w->d[i];
}

/* Remove working-set entry l: shift R's columns and re-triangularise, rotating J alike. */
static void drop(wqp_work *w, int l) {
    int n = w->n, q = w->n_active, i, j;
    for (j = l; j < q - 1; ++j) {
        for (i = 0; i <= j + 1; ++i) AT(w->R, i, j, n) = AT(w->R, i, j + 1, n);
        w->active[j] = w->active[j + 1];
        w->lambda[j] = w->lambda[j + 1];
    }
    for (j = l; j < q - 1; ++j) {
        double c, s;
        double a = AT(w->R, j, j, n), b = AT(w->R, j + 1, j, n);
        givens(a, b, &c, &s);
        for (i = j; i < q - 1; ++i) {
            double x = AT(w->R, j, i, n), y = AT(w->R, j + 1, i, n);
            AT(w->R, j, i, n) = c * x + s * y;
            AT(w->R, j + 1, i, n) = -s * x + c * y;
        }
        AT(w->R, j + 1, j, n) = 0.0;
        rotate_J(w, j, j + 1, c, s);
    }
    w->n_active = q - 1;
}

static int is_active(const wqp_work *w, int c) {
    int i;
    for (i = 0; i < w->n_active; ++i)
        if (w->active[i] == c || w->active[i] == (c ^ 1)) return 1;
    return 0;
}

/* The violated constraint to add: the first violated one of the warm list, else the most
 * violated (scaled by the row norm). Returns -1 when x is feasible. */
static int choose(const wqp_qp *qp, wqp_work *w, const int *warm, int n_warm, int *next_warm,
                  const double *x) {
    int best = -1, c, i;
    double worst = 0.0;
    while (*next_warm < n_warm) {
        c = warm[(*next_warm)++];
        if (c < 0 || c >= 2 * qp->m || is_active(w, c)) continue;
        if (!isfinite(bound_of(qp, c))) continue;
        if (normal_dot(qp, c, x) - bound_of(qp, c) < -w->tol * (1.0 + fabs(bound_of(qp, c))))
            return c;
    }
    for (i = 0; i < qp->m; ++i) { /* one dot product per row serves both of its sides */
        const double *a = qp->A + (size_t)i * (size_t)qp->n;
        double ax = 0.0, lo = qp->lb[i], up = qp->ub[i], s;
        int j;
        if (!isfinite(lo) && !isfinite(up)) continue;
        for (j = 0; j < qp->n; ++j) ax += a[j] * x[j];
        if (isfinite(lo) && !is_active(w, 2 * i)) {
            s = ax - lo;
            if (s < -w->tol * (1.0 + fabs(lo)) && s / w->rownorm[i] < worst) {
                worst = s / w->rownorm[i];
                best = 2 * i;
            }
        }
        if (isfinite(up) && !is_active(w, 2 * i + 1)) {
            s = up - ax;
            if (s < -w->tol * (1.0 + fabs(up)) && s / w->rownorm[i] < worst) {
                worst = s / w->rownorm[i];
                best = 2 * i + 1;
            }
        }
    }
    return best;
}

int wqp_solve(const wqp_qp *qp, wqp_work *w, const int *warm, int n_warm, double *x) {
    int n, i, j, k, next_warm = 0;
    if (qp == NULL || w == NULL || x == NULL || qp->n != w->n || qp->m != w->m) return WQP_BAD_INPUT;
    if (qp->L == NULL || qp->g == NULL || (qp->m > 0 && (qp->A == NULL || qp->lb == NULL || qp->ub == NULL)))
        return WQP_BAD_INPUT;
    n = qp->n;
    for (i = 0; i < n; ++i)
        if (!(fabs(AT(qp->L, i, i, n)) > 0.0) || !isfinite(qp->g[i])) return WQP_BAD_INPUT;
    for (i = 0; i < qp->m; ++i) {
        double s = 0.0;
        if (isnan(qp->lb[i]) || isnan(qp->ub[i]) || qp->lb[i] >= qp->ub[i]) return WQP_BAD_INPUT;
        for (j = 0; j < n; ++j) s += AT(qp->A, i, j, n) * AT(qp->A, i, j, n);
        w->rownorm[i] = s > 0.0 ? sqrt(s) : 1.0;
    }
    /* J = L^-T: given (constant Hessian) or solve L Y = I column by column, J = Y'. */
    if (qp->Jinit != NULL) {
        for (i = 0; i < n * n; ++i) w->J[i] = qp->Jinit[i];
    } else for (j = 0; j < n; ++j) {
        for (i = 0; i < n; ++i) {
            double s = (i == j) ? 1.0 : 0.0;
            for (k = 0; k < i; ++k) s -= AT(qp->L, i, k, n) * AT(w->J, j, k, n);
            AT(w->J, j, i, n) = s / AT(qp->L, i, i, n);
        }
    }
    /* x = -H^-1 g = -J J' g */
    for (k = 0; k < n; ++k) {
        double s = 0.0;
        for (i = 0; i < n; ++i) s += AT(w->J, i, k, n) * qp->g[i];
        w->d[k] = s;
    }
    for (i = 0; i < n; ++i) {
        double s = 0.0;
        for (k = 0; k < n; ++k) s += AT(w->J, i, k, n) * w->d[k];
        x[i] = -s;
    }
    w->n_active = 0;
    w->iterations = 0;
    for (;;) {
        int p = choose(qp, w, warm, n_warm, &next_warm, x);
        double up = 0.0;
        if (p < 0) return WQP_SOLVED;
        for (;;) {
            int q = w->n_active, l = -1;
            double t1 = INFINITY, t2 = INFINITY, t, zn = 0.0, dn = 0.0, sp;
            if (++w->iterations > w->max_iter) return WQP_MAX_ITER;
            project(qp, w, p);
            for (i = 0; i < n; ++i) {
                double s = 0.0;
                for (k = q; k < n; ++k) s += AT(w->J, i, k, n) * w->d[k];
                w->z[i] = s;
            }
            for (i = q - 1; i >= 0; --i) { /* R r = d(0:q) */
                double s = w->d[i];
                for (k = i + 1; k < q; ++k) s -= AT(w->R, i, k, n) * w->r[k];
                w->r[i] = s / AT(w->R, i, i, n);
            }
            for (i = 0; i < q; ++i)
                if (w->r[i] > 0.0 && w->lambda[i] / w->r[i] < t1) {
                    t1 = w->lambda[i] / w->r[i];
                    l = i;
                }
            for (k = 0; k < n; ++k) dn += w->d[k] * w->d[k];
            for (k = q; k < n; ++k) zn += w->d[k] * w->d[k];
            sp = normal_dot(qp, p, x) - bound_of(qp, p);
            /* z = 0 when n_p depends on the working set: only a dual step is possible */
            if (zn > 1e-14 * dn) t2 = -sp / zn;
            t = t1 < t2 ? t1 : t2;
            if (!isfinite(t)) return WQP_INFEASIBLE;
            for (i = 0; i < q; ++i) w->lambda[i] -= t * w->r[i];
            up += t;
            if (isfinite(t2)) {
                for (i = 0; i < n; ++i) x[i] += t * w->z[i];
            }
            if (t2 <= t1) {
                add_column(w);
                w->active[q] = p;
                w->lambda[q] = up;
                w->n_active = q + 1;
                break;
            }
            drop(w, l);
        }
    }
}
