/*
 * walkopt_loop: a whole closed-loop run in C99 around walkopt_lmpc_step, the same loop as
 * walkopt.simulation.closed_loop.simulate (its reference): every T one MPC tick, the first jerk
 * applied, the LIPM integrated exactly on a fine grid of n_sub instants per T, the push felt once
 * at its fine instant (before that sample's decision when it is at a sample), the swing foot moved
 * in a straight line to the latest planned footstep and landed on the last plan's, the run stopped
 * at the first solver failure or when the CoM is farther than fall_distance from the support feet.
 *
 * Optionally (cfg.judge = 1) the run is also judged as walkopt.simulation.metrics.judge_fall does:
 * the true CoP on the fine grid against the true support (sole, or the convex hull of both soles
 * between two single supports), and the CoM at the check sample against the unperturbed run; the
 * first event in time (ties: in the order of the WALKOPT_EVENT_* codes) is kept and the run stops as
 * soon as no later tick could give an earlier one.
 *
 *   walkopt_loop_state st;                 // caller-owned; no heap, no global state
 *   status = walkopt_loop_simulate(&cfg, &st, &rec);             // a whole run, or in steps:
 *   status = walkopt_loop_start(&cfg, &st, &rec);
 *   status = walkopt_loop_run(&cfg, &st, until, &rec);           // stop at until, copy st, ...
 *
 * The state holds no pointers: a copy (struct assignment, memcpy) resumes independently of the
 * original, e.g. every push size of a bisection from the run stopped just before the push.
 * Only the fixed gait timing of walkopt_tables.h is supported: with WALKOPT_ADAPTIVE_TIMING (a C MPC
 * that re-times touchdowns) every entry point returns WALKOPT_BAD_INPUT.
 */
#ifndef WALKOPT_LOOP_H
#define WALKOPT_LOOP_H

#include "walkopt_lmpc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fall events, numbered in the alphabetical order of the Python reasons (judge_fall's tie rule) */
#define WALKOPT_EVENT_NONE 0
#define WALKOPT_EVENT_COM_DIVERGED 1     /* "com_diverged" */
#define WALKOPT_EVENT_COP_OUTSIDE 2      /* "cop_outside_sole" */
#define WALKOPT_EVENT_NOT_RECOVERED 3    /* "not_recovered" */
#define WALKOPT_EVENT_SOLVER_FAILURE 4   /* "solver_failure" */

/* Largest fine intervals per T accepted (the fine grid's length must fit an int). */
#define WALKOPT_LOOP_MAX_SUB ((2147483647 - 1) / WALKOPT_TICKS)

typedef struct {
    double com_x[3], com_y[3];  /* CoM at sample 0: position [m], velocity [m/s], acc. [m/s^2] */
    double feet[2][3];          /* F_0, F_1 on the ground at the start (x, y, yaw) [m, rad] */
    double swing[2];            /* where the foot that lands next starts [m] */
    const double *reference;    /* n_reference x 3 (x, y, yaw): the reference footsteps */
    int n_reference;            /* WALKOPT_N_REFERENCE (the generated count) */
    int n_sub;                  /* fine instants per T, 1 ... WALKOPT_LOOP_MAX_SUB */
    double fall_distance;       /* CoM this far [m] from every support foot: the run stops */
    int push_sample;            /* k of the push's fine instant k T + i T / n_sub; -1: no push */
    int push_index;             /* i, 0 ... n_sub - 1 (0: felt before sample k's decision) */
    double push_offset;         /* its offset in interval k [s], 0 ... T */
    double push_dv[2];          /* CoM velocity change [m/s] */
    int judge;                  /* 1: judge the fall and stop at the first event; 0: run only */
    const double *sole;         /* judge: WALKOPT_V x 2 vertices of the true sole, CCW [m] */
    double sole_tolerance;      /* judge: CoP farther out than this [m] is outside */
    int check_sample;           /* judge: sample of the return check; -1: none */
    double check_com[2];        /* judge: the unperturbed CoM position at that sample [m] */
    double return_tolerance;    /* judge: CoM farther than this [m] from it: not recovered */
} walkopt_loop_config;

typedef struct { /* the fields up to swing are read by walkopt/simulation/fast_loop.py */
    int sample;                               /* the next tick to solve */
    int finished;                             /* 1: the run is over */
    int n_landed;                             /* footsteps landed, F_0 ... F_{n_landed - 1} */
    int n_ticks, n_fine;                      /* ticks solved and fine instants passed */
    int failure_sample, failure_status, failure_fallback; /* -1: no solver failure */
    int diverged_sample;                      /* -1: the CoM stayed near the feet */
    int event;                                /* judge: WALKOPT_EVENT_* of the first event */
    double event_time, event_value;           /* its time [s]; CoP distance or CoM gap [m] */
    double x[3][2];                           /* CoM state (rows pos, vel, acc; columns x, y) */
    double feet[WALKOPT_N_FOOTSTEPS][3];      /* landed footsteps (x, y, yaw) */
    double touchdown_time[WALKOPT_N_FOOTSTEPS];
    double swing[2];                          /* the foot that lands next [m] */
    int hull_a, hull_b, hull_n;               /* judge: the support polygon last used */
    double hull_normal[2 * WALKOPT_V][2], hull_offset[2 * WALKOPT_V];
    walkopt_lmpc_workspace mpc;
} walkopt_loop_state;

/* Where a run is recorded (all arrays caller-owned, row-major; NULL record: nothing recorded). */
typedef struct {
    int fine_capacity;    /* rows of the fine arrays; >= WALKOPT_TICKS n_sub + 1 */
    double *states;       /* (WALKOPT_TICKS + 1) x 3 x 2: CoM at the ticks and after the last */
    double *jerks;        /* WALKOPT_TICKS x 2: jerk applied [m/s^3] */
    double *planned;      /* WALKOPT_TICKS x 2: next footstep planned at each tick [m] */
    double *solve_time;   /* WALKOPT_TICKS: CPU time of walkopt_lmpc_step [s]; may be NULL */
    double *fine_time;    /* fine_capacity: the fine grid [s] */
    double *fine_com;     /* fine_capacity x 3 x 2: CoM state on it */
    double *fine_swing;   /* fine_capacity x 2: the foot that lands next [m] */
    int *fine_step;       /* fine_capacity: the footstep it goes to */
} walkopt_loop_record;

/* Check cfg and rec, prepare st at sample 0 (state 0 recorded). WALKOPT_BAD_INPUT: a null
 * pointer, a value out of its range or not finite; nothing is run. */
int walkopt_loop_start(const walkopt_loop_config *cfg, walkopt_loop_state *st,
                       walkopt_loop_record *rec);

/* Run the ticks of st from st->sample while below `until` (<= WALKOPT_TICKS) and the run is
 * not over. WALKOPT_OK, or WALKOPT_BAD_INPUT (bad arguments, or st not started: nothing run). */
int walkopt_loop_run(const walkopt_loop_config *cfg, walkopt_loop_state *st, int until,
                     walkopt_loop_record *rec);

/* A whole run in one call: walkopt_loop_start, then walkopt_loop_run to the end of the walk. */
int walkopt_loop_simulate(const walkopt_loop_config *cfg, walkopt_loop_state *st,
                          walkopt_loop_record *rec);

/* sizeof(walkopt_loop_state), for callers that allocate it themselves (e.g. Python). */
unsigned long walkopt_loop_state_size(void);

#ifdef __cplusplus
}
#endif

#endif
