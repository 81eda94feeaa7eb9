/* Example: the walk in closed loop, in C. Prints, as CSV, the CoM and CoP at every tick, then the
 * footsteps that landed. `make run` builds and runs it unperturbed;
 * `./walkopt_main K DVX DVY` adds (DVX, DVY) [m/s] to the CoM velocity at sample K, before that
 * tick's decision (a push). */
#include <stdio.h>
#include <stdlib.h>

#include "walkopt_lmpc.h"

int main(int argc, char **argv) {
    static walkopt_lmpc_workspace ws;
    walkopt_lmpc_input in;
    walkopt_lmpc_output out;
    double footsteps[WALKOPT_N_FOOTSTEPS][3];
    double x[3], y[3], swing[2];
    const double T = WALKOPT_T, h_g = WALKOPT_COM_HEIGHT / WALKOPT_GRAVITY;
    int k, i, landed = 2, status, push_sample = -1, end = WALKOPT_TICKS;
    double push[2] = {0.0, 0.0};
    if (argc == 4) {
        push_sample = atoi(argv[1]);
        push[0] = atof(argv[2]);
        push[1] = atof(argv[3]);
    } else if (argc != 1) {
        fprintf(stderr, "usage: %s [K DVX DVY]\n", argv[0]);
        return 2;
    }
    if (walkopt_lmpc_init(&ws) != WALKOPT_OK) return 1;
    for (i = 0; i < 2; ++i) {
        footsteps[i][0] = walkopt_reference[i][0];
        footsteps[i][1] = walkopt_reference[i][1];
        footsteps[i][2] = walkopt_reference[i][2];
    }
    x[0] = (footsteps[0][0] + footsteps[1][0]) / 2;
    y[0] = (footsteps[0][1] + footsteps[1][1]) / 2;
    x[1] = x[2] = y[1] = y[2] = 0.0;
    swing[0] = footsteps[0][0];
    swing[1] = footsteps[0][1];
    printf("time_s,com_x_m,com_y_m,cop_x_m,cop_y_m,jerk_x,jerk_y,status\n");
    for (k = 0; k < end; ++k) {
        const int next = landed;
        if (k == push_sample) {
            x[1] += push[0];
            y[1] += push[1];
        }
        in.sample = k;
        for (i = 0; i < 3; ++i) {
            in.com_x[i] = x[i];
            in.com_y[i] = y[i];
        }
        in.footsteps = &footsteps[0][0];
        in.n_landed = landed;
        in.swing[0] = swing[0];
        in.swing[1] = swing[1];
        in.reference = &walkopt_reference[0][0];
        in.n_reference = WALKOPT_N_REFERENCE;
        status = walkopt_lmpc_step(&ws, &in, &out);
        if (status == WALKOPT_BAD_INPUT) return 2;
        printf("%.4f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%d\n", k * T, x[0], y[0], x[0] - h_g * x[2],
               y[0] - h_g * y[2], out.jerk[0], out.jerk[1], status);
        /* exact LIPM integration over T under constant jerk, (1)-(3) */
        x[0] += T * x[1] + T * T / 2 * x[2] + T * T * T / 6 * out.jerk[0];
        x[1] += T * x[2] + T * T / 2 * out.jerk[0];
        x[2] += T * out.jerk[0];
        y[0] += T * y[1] + T * T / 2 * y[2] + T * T * T / 6 * out.jerk[1];
        y[1] += T * y[2] + T * T / 2 * out.jerk[1];
        y[2] += T * out.jerk[1];
        /* the swing foot moves straight to the planned footstep, landing at the touchdown the
         * tick chose (the nominal one unless step timing is adaptive) */
        if (out.touchdown >= 0 && k >= out.liftoff) {
            const int left = out.touchdown - k;
            swing[0] += (out.footsteps[0][0] - swing[0]) / left;
            swing[1] += (out.footsteps[0][1] - swing[1]) / left;
            if (left == 1) {
                if (next == WALKOPT_N_FOOTSTEPS - 1) end = k + 1 + WALKOPT_TICKS - walkopt_touchdown[next];
                footsteps[next][0] = out.footsteps[0][0];
                footsteps[next][1] = out.footsteps[0][1];
                footsteps[next][2] = walkopt_reference[next][2];
                swing[0] = footsteps[next - 1][0];
                swing[1] = footsteps[next - 1][1];
                landed = next + 1;
            }
        }
    }
    printf("footstep,x_m,y_m,yaw_rad\n");
    for (i = 0; i < landed; ++i)
        printf("%d,%.9f,%.9f,%.9f\n", i, footsteps[i][0], footsteps[i][1], footsteps[i][2]);
    return 0;
}
