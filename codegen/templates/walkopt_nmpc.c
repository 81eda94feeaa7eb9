/* walkopt_nmpc: one tick of the nonlinear MPC in C99 (SQP around wqp). See walkopt_nmpc.h. Never
 * edited by hand in a generated directory: this file is a template of walkopt's codegen/. */
#include "walkopt_nmpc.h"

#include <math.h>
#include <stddef.h>

#include "walkopt_nlp.h"

/* Armijo's sufficient-decrease fraction, and the halvings of the step tried before giving up. */
#define ARMIJO 1e-4
#define MAX_HALVINGS 30

/* The blocks of w: (length, 1 for jerks (shifted by samples) or 0 (shifted by steps)). */
static const int block_size[5] = {WALKOPT_N, WALKOPT_M, WALKOPT_N, WALKOPT_M, WALKOPT_M};
static const int block_jerk[5] = {1, 0, 1, 0, 0};

unsigned long walkopt_nmpc_workspace_size(void) { return (unsigned long)sizeof(walkopt_nmpc_workspace); }

int walkopt_nmpc_init(walkopt_nmpc_workspace *ws, const walkopt_nmpc_settings *settings) {
    int i;
    if (ws == NULL) return WALKOPT_BAD_INPUT;
    if (settings != NULL) {
        if (settings->mode != WALKOPT_NMPC_RTI && settings->mode != WALKOPT_NMPC_CONVERGED) return WALKOPT_BAD_INPUT;
        if (settings->max_iter < 1 || settings->max_iter > WALKOPT_NMPC_MAX_ITER) return WALKOPT_BAD_INPUT;
        if (!(settings->tol > 0.0) || !isfinite(settings->tol)) return WALKOPT_BAD_INPUT;
        ws->settings = *settings;
    } else {
        ws->settings.mode = WALKOPT_NMPC_CONVERGED;
        ws->settings.max_iter = WALKOPT_NL_MAX_ITER;
        ws->settings.tol = WALKOPT_NL_TOL;
    }
    if (wqp_init(&ws->qp, WALKOPT_NL_NW, WALKOPT_NL_NG) != WQP_SOLVED) return WALKOPT_BAD_INPUT;
    for (i = 0; i < WALKOPT_NL_NW * WALKOPT_NL_NW; ++i) ws->J[i] = walkopt_nl_J[i];
    for (i = 0; i < WALKOPT_NL_NW; ++i) ws->J_end[i] = walkopt_nl_J_end[i];
    ws->n_warm = 0;
    ws->last_sample = -1;
    ws->last_landed = -1;
    return WALKOPT_OK;
}

static int finite_all(const double *x, size_t n) {
    size_t i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* The last solution moved to this sample: jerks by the samples elapsed, footsteps and yaws by the
 * steps landed, last entries repeated. 0 when there is none (or it is too old). */
static int shifted(const walkopt_nmpc_workspace *ws, const walkopt_lmpc_input *in, double *w) {
    const int dk = in->sample - ws->last_sample, dc = in->n_landed - ws->last_landed;
    int b, i, start = 0;
    if (ws->last_sample < 0 || dk <= 0 || dk >= WALKOPT_N || dc < 0) return 0;
    for (b = 0; b < 5; ++b) {
        const int n = block_size[b], shift = block_jerk[b] ? dk : dc;
        for (i = 0; i < n; ++i) {
            const int from = i + shift < n ? i + shift : n - 1;
            w[start + i] = ws->last_w[start + from];
        }
        start += n;
    }
    return 1;
}

/* Zero jerk, the reference footsteps and yaws of the tick's parameters. */
static void reference_guess(const double *p, double *w) {
    int i;
    for (i = 0; i < WALKOPT_NL_NW; ++i) w[i] = 0.0;
    for (i = 0; i < WALKOPT_M; ++i) {
        w[WALKOPT_N + i] = p[WALKOPT_P_FOOTSTEP_REF + i];
        w[2 * WALKOPT_N + WALKOPT_M + i] = p[WALKOPT_P_FOOTSTEP_REF + WALKOPT_M + i];
        w[2 * WALKOPT_N + 2 * WALKOPT_M + i] = p[WALKOPT_P_FOOTSTEP_THETA + i];
    }
}

/* Sum of the rows' violations of lbg <= g <= ubg. */
static double violation(const walkopt_nmpc_workspace *ws, const double *g) {
    double s = 0.0;
    int i;
    for (i = 0; i < WALKOPT_NL_NG; ++i) {
        if (g[i] < ws->lbg[i]) s += ws->lbg[i] - g[i];
        if (g[i] > ws->ubg[i]) s += g[i] - ws->ubg[i];
    }
    return s;
}

/* f, grad f, g and dg/dw at ws->w; dg/dw's numeric nonzeros by row into A_row/A_col/A_val.
 * 0 when CasADi fails or a value is not finite (inputs so large that the data overflow). */
static int linearise(walkopt_nmpc_workspace *ws) {
    const double *arg[WALKOPT_NL_CASADI_ARG + 1];
    double *res[WALKOPT_NL_CASADI_RES + 1];
    int i, k, nnz = 0;
    arg[0] = ws->w;
    arg[1] = ws->param;
    res[0] = &ws->f;
    res[1] = ws->grad;
    res[2] = ws->g;
    res[3] = ws->jac;
    if (walkopt_nlp_linear(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return 0;
    if (!isfinite(ws->f) || !finite_all(ws->grad, WALKOPT_NL_NW) || !finite_all(ws->g, WALKOPT_NL_NG))
        return 0;
    for (i = 0; i < WALKOPT_NL_NG; ++i) {
        ws->A_row[2 * i] = nnz;
        for (k = walkopt_nl_jac_start[i]; k < walkopt_nl_jac_start[i + 1]; ++k) {
            if (!isfinite(ws->jac[k])) return 0;
            if (ws->jac[k] != 0.0) { /* e.g. sin(theta) = 0 at theta = 0 */
                ws->A_col[nnz] = walkopt_nl_jac_col[k];
                ws->A_val[nnz++] = ws->jac[k];
            }
        }
        ws->A_row[2 * i + 1] = nnz;
        ws->lb[i] = ws->lbg[i] - ws->g[i];
        ws->ub[i] = ws->ubg[i] - ws->g[i];
    }
    return 1;
}

/* f and g at w (the line search's trial points); 0 on failure or non-finite values. */
static int values(walkopt_nmpc_workspace *ws, const double *w, double *f, double *g) {
    const double *arg[WALKOPT_NL_CASADI_ARG + 1];
    double *res[WALKOPT_NL_CASADI_RES + 1];
    arg[0] = w;
    arg[1] = ws->param;
    res[0] = f;
    res[1] = g;
    if (walkopt_nlp_values(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return 0;
    return isfinite(*f) && finite_all(g, WALKOPT_NL_NG);
}

/* The QP of the linearisation at ws->w, warm-started from ws->warm; d into ws->d. */
static int solve_qp(walkopt_nmpc_workspace *ws) {
    wqp_qp qp;
    qp.n = WALKOPT_NL_NW;
    qp.m = WALKOPT_NL_NG;
    qp.J = ws->J;
    qp.J_end = ws->J_end;
    qp.g = ws->grad;
    qp.A = NULL;
    qp.lb = ws->lb;
    qp.ub = ws->ub;
    qp.G = NULL; /* A changes with theta: wqp forms the columns of A H^-1 A' it needs */
    qp.G_row = qp.G_col = NULL;
    qp.G_val = NULL;
    qp.row_scale = NULL;
    qp.A_row = ws->A_row;
    qp.A_col = ws->A_col;
    qp.A_val = ws->A_val;
    return wqp_solve(&qp, &ws->qp, ws->qp_doubles, ws->qp_ints, ws->warm, ws->n_warm, ws->d);
}

/* The QP's working set as the next QP's warm start; with shift, the CoP rows moved one sample
 * earlier (for the next tick). */
static void keep_active_set(walkopt_nmpc_workspace *ws, int shift) {
    const int *active = wqp_active(ws->qp_ints);
    int i;
    ws->n_warm = 0;
    for (i = 0; i < ws->qp.n_active; ++i) {
        const int con = active[i], row = con / 2;
        if (!shift || row >= WALKOPT_NL_COP_ROWS) {
            ws->warm[ws->n_warm++] = con;
        } else if (row >= WALKOPT_ROWS_PER_SAMPLE) {
            ws->warm[ws->n_warm++] = con - 2 * WALKOPT_ROWS_PER_SAMPLE;
        }
    }
}

/* The last QP's multipliers by row, y_i (the Lagrangian's sign: the QP's stationarity reads
 * H d + grad f + sum_i y_i a_i = 0), from its working set. */
static void row_multipliers(walkopt_nmpc_workspace *ws) {
    const int *active = wqp_active(ws->qp_ints);
    const double *lambda = wqp_lambda(ws->qp_doubles);
    int i;
    for (i = 0; i < WALKOPT_NL_NG; ++i) ws->y[i] = 0.0;
    for (i = 0; i < ws->qp.n_active; ++i)
        ws->y[active[i] / 2] += (active[i] & 1) ? lambda[i] : -lambda[i];
}

/* J of the Hessian of the Lagrangian H + sum_i y_i d2g_i/dw2 in the yaws' rows and columns
 * (those of the jerks and positions stay the cost's): with H_L = [A C; C' D] (A the constant
 * block, L_A^-T its table J_A), J = [J_A, -Z J_S; 0, J_S] where Z = A^-1 C and J_S = L_S^-T for
 * L_S L_S' = D - C' Z. Only J's last M columns change. When a pivot of L_S falls below a
 * hundredth of the cost's (not positive definite enough) or CasADi fails, J is the table's. */
static void update_hessian(walkopt_nmpc_workspace *ws) {
#if WALKOPT_NL_THETA_CURVATURE
    enum { M = WALKOPT_M, NW = WALKOPT_NL_NW, NU = WALKOPT_NL_NW - WALKOPT_M };
    const double *arg[WALKOPT_NL_CASADI_ARG + 1];
    double *res[WALKOPT_NL_CASADI_RES + 1];
    double K[M * NW], S[M * M], L[M * M], inv[M * M], JS[M * M], Z[M][NU], t[NU];
    int i, j, k, a, ok = 1;
    arg[0] = ws->w;
    arg[1] = ws->param;
    arg[2] = ws->y;
    res[0] = K; /* column-major: K[j * M + a] = d2(y'g)/d theta_a dw_j */
    if (walkopt_nlp_theta_curvature(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) ok = 0;
    for (i = 0; i < M * NW && ok; ++i)
        if (!isfinite(K[i])) ok = 0;
    for (a = 0; a < M && ok; ++a) { /* Z[a] = A^-1 C[:, a] = J_A (J_A' c_a) */
        for (i = 0; i < NU; ++i) t[i] = 0.0;
        for (i = 0; i < NU; ++i) {
            const double c = K[i * M + a];
            if (c != 0.0)
                for (k = i; k < walkopt_nl_J_end[i]; ++k) t[k] += c * walkopt_nl_J[i * NW + k];
        }
        for (i = 0; i < NU; ++i) {
            double s = 0.0;
            for (k = i; k < walkopt_nl_J_end[i]; ++k) s += walkopt_nl_J[i * NW + k] * t[k];
            Z[a][i] = s;
        }
    }
    for (a = 0; a < M && ok; ++a) /* S = D - C' Z (row-major, symmetric) */
        for (j = 0; j < M; ++j) {
            double s = walkopt_nl_H_theta[a * M + j] + K[(NU + j) * M + a];
            for (i = 0; i < NU; ++i) s -= K[i * M + a] * Z[j][i];
            S[a * M + j] = s;
        }
    for (j = 0; j < M && ok; ++j) { /* L L' = S, L lower, row-major */
        double s = S[j * M + j];
        for (k = 0; k < j; ++k) s -= L[j * M + k] * L[j * M + k];
        if (!(s > 0.01 * walkopt_nl_H_theta[j * M + j])) {
            ok = 0;
            break;
        }
        L[j * M + j] = sqrt(s);
        for (i = j + 1; i < M; ++i) {
            double u = S[i * M + j];
            for (k = 0; k < j; ++k) u -= L[i * M + k] * L[j * M + k];
            L[i * M + j] = u / L[j * M + j];
        }
        for (k = j + 1; k < M; ++k) L[j * M + k] = 0.0;
    }
    if (ok) {
        for (j = 0; j < M; ++j) /* inv = L^-1 (lower), column j */
            for (i = 0; i < M; ++i) {
                double u = i == j ? 1.0 : 0.0;
                if (i < j) {
                    inv[i * M + j] = 0.0;
                    continue;
                }
                for (k = j; k < i; ++k) u -= L[i * M + k] * inv[k * M + j];
                inv[i * M + j] = u / L[i * M + i];
            }
        for (i = 0; i < M; ++i) /* J_S = inv' */
            for (j = 0; j < M; ++j) JS[i * M + j] = inv[j * M + i];
    }
    for (i = 0; i < NW; ++i) {
        for (j = 0; j < M; ++j) {
            double v;
            if (!ok) {
                v = walkopt_nl_J[i * NW + NU + j];
            } else if (i < NU) {
                v = 0.0;
                for (a = 0; a < M; ++a) v -= Z[a][i] * JS[a * M + j];
            } else {
                v = JS[(i - NU) * M + j];
            }
            ws->J[i * NW + NU + j] = v;
        }
        ws->J_end[i] = ok ? NW : walkopt_nl_J_end[i];
    }
#else
    (void)ws;
#endif
}

/* Largest |multiplier| of the last QP (the l1 merit's penalty must exceed it). */
static double largest_multiplier(const walkopt_nmpc_workspace *ws) {
    const double *lambda = wqp_lambda(ws->qp_doubles);
    double big = 0.0;
    int i;
    for (i = 0; i < ws->qp.n_active; ++i)
        if (fabs(lambda[i]) > big) big = fabs(lambda[i]);
    return big;
}

/* The backtracking line search on the l1 merit function along ws->d; the accepted point into
 * ws->w. 0 when no step of length >= 2^-MAX_HALVINGS decreases it enough. */
static int line_search(walkopt_nmpc_workspace *ws, double *mu) {
    const double lambda_max = largest_multiplier(ws);
    double viol0 = violation(ws, ws->g), phi0, slope, alpha = 1.0;
    int h, i;
    if (*mu < 1.5 * lambda_max) *mu = 1.5 * lambda_max;
    phi0 = ws->f + *mu * viol0;
    slope = -*mu * viol0;
    for (i = 0; i < WALKOPT_NL_NW; ++i) slope += ws->grad[i] * ws->d[i];
    /* rounding: a merit this close to phi0 counts as no increase */
    for (h = 0; h <= MAX_HALVINGS; ++h, alpha *= 0.5) {
        double f, phi;
        for (i = 0; i < WALKOPT_NL_NW; ++i) ws->trial[i] = ws->w[i] + alpha * ws->d[i];
        if (!values(ws, ws->trial, &f, ws->g_trial)) continue;
        phi = f + *mu * violation(ws, ws->g_trial);
        if (slope >= 0.0 || phi <= phi0 + ARMIJO * alpha * slope + 1e-13 * (1.0 + fabs(phi0))) {
            for (i = 0; i < WALKOPT_NL_NW; ++i) ws->w[i] = ws->trial[i];
            return 1;
        }
    }
    return 0;
}

/* max |d_i| */
static double step_norm(const double *d) {
    double big = 0.0;
    int i;
    for (i = 0; i < WALKOPT_NL_NW; ++i)
        if (fabs(d[i]) > big) big = fabs(d[i]);
    return big;
}

int walkopt_nmpc_step(walkopt_nmpc_workspace *ws, const walkopt_lmpc_input *in,
                      walkopt_nmpc_output *out) {
    const double *arg[WALKOPT_NL_CASADI_ARG + 1];
    double *res[WALKOPT_NL_CASADI_RES + 1];
    int i, warm_start, one_qp, iter = 0, qp_iterations = 0, status = WALKOPT_MAX_ITER;
    int kind = WALKOPT_FALLBACK_NONE;
    double mu = 0.0;
    if (ws == NULL || out == NULL || !walkopt_lmpc_input_ok(in, in ? in->sample : -1, -1))
        return WALKOPT_BAD_INPUT; /* the linear MPC's check, the nominal timing */
    walkopt_lmpc_parameters(in, ws->param);
    arg[0] = ws->param;
    res[0] = ws->lbg;
    res[1] = ws->ubg;
    if (walkopt_nlp_bounds(arg, res, ws->casadi_iw, ws->casadi_w, 0) != 0) return WALKOPT_BAD_INPUT;
    for (i = 0; i < WALKOPT_NL_NG; ++i)
        if (isnan(ws->lbg[i]) || isnan(ws->ubg[i]) || ws->lbg[i] > ws->ubg[i]) return WALKOPT_BAD_INPUT;
    warm_start = shifted(ws, in, ws->w);
    if (!warm_start) reference_guess(ws->param, ws->w);
    if (ws->last_sample != in->sample - 1) ws->n_warm = 0;
    /* real-time iteration: one full step from the shifted solution */
    one_qp = ws->settings.mode == WALKOPT_NMPC_RTI && warm_start;
    for (;;) {
        int qp_status;
        if (!linearise(ws)) return WALKOPT_BAD_INPUT; /* out untouched */
        qp_status = solve_qp(ws);
        ++iter;
        qp_iterations += ws->qp.iterations;
        if (qp_status == WQP_BAD_INPUT) return WALKOPT_BAD_INPUT;
        if (qp_status != WQP_SOLVED) {
            status = qp_status == WQP_INFEASIBLE ? WALKOPT_INFEASIBLE : WALKOPT_MAX_ITER;
            break;
        }
        keep_active_set(ws, 0);
        if (one_qp || step_norm(ws->d) <= ws->settings.tol) {
            for (i = 0; i < WALKOPT_NL_NW; ++i) ws->w[i] += ws->d[i];
            status = WALKOPT_OK;
            break;
        }
        if (iter >= ws->settings.max_iter) break; /* WALKOPT_MAX_ITER */
        if (!line_search(ws, &mu)) break;
        row_multipliers(ws);
        update_hessian(ws);
    }
    if (status != WALKOPT_OK) {
        ws->n_warm = 0;
        kind = shifted(ws, in, ws->w) ? WALKOPT_FALLBACK_SHIFTED : WALKOPT_FALLBACK_REFERENCE;
        if (kind == WALKOPT_FALLBACK_REFERENCE) reference_guess(ws->param, ws->w);
    } else {
        keep_active_set(ws, 1);
        row_multipliers(ws); /* the next tick's first QP starts from this curvature */
        update_hessian(ws);
        for (i = 0; i < WALKOPT_NL_NW; ++i) ws->last_w[i] = ws->w[i];
        ws->last_sample = in->sample;
        ws->last_landed = in->n_landed;
    }
    for (i = 0; i < WALKOPT_NL_NW; ++i) out->w[i] = ws->w[i];
    out->iterations = iter;
    out->qp_iterations = qp_iterations;
    out->fallback = kind;
    out->jerk[0] = out->w[0];
    out->jerk[1] = out->w[WALKOPT_N + WALKOPT_M];
    for (i = 0; i < WALKOPT_M; ++i) {
        out->footsteps[i][0] = out->w[WALKOPT_N + i];
        out->footsteps[i][1] = out->w[2 * WALKOPT_N + WALKOPT_M + i];
        out->theta[i] = out->w[2 * WALKOPT_N + 2 * WALKOPT_M + i];
    }
    return status;
}
