/* Example: the unperturbed walk in closed loop with the nonlinear MPC, in C. Prints, as CSV, the
 * CoM and CoP at every tick, then the footsteps that landed (with their yaws). `make run` builds
 * and runs it in the converged mode; `./walkopt_nmpc_main rti` in the real-time-iteration mode. */
#include <stdio.h>
#include <string.h>

#include "walkopt_nmpc.h"

int main(int argc, char **argv) {
    static walkopt_nmpc_workspace ws;
    walkopt_nmpc_settings settings = {WALKOPT_NMPC_CONVERGED, WALKOPT_NL_MAX_ITER, WALKOPT_NL_TOL};
    walkopt_lmpc_input in;
    walkopt_nmpc_output out;
    double footsteps[WALKOPT_N_FOOTSTEPS][3];
    double x[3], y[3], swing[2];
    const double T = WALKOPT_T, h_g = WALKOPT_COM_HEIGHT / WALKOPT_GRAVITY;
    int k, i, landed = 2, status;
    if (argc > 1 && strcmp(argv[1], "rti") == 0) settings.mode = WALKOPT_NMPC_RTI;
    if (walkopt_nmpc_init(&ws, &settings) != WALKOPT_OK) return 1;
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
    for (k = 0; k < WALKOPT_TICKS; ++k) {
        const int next = landed;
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
        status = walkopt_nmpc_step(&ws, &in, &out);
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
        /* the swing foot moves straight to the planned footstep, landing at touchdown with the
         * planned yaw */
        if (next < WALKOPT_N_FOOTSTEPS && k >= walkopt_liftoff[next]) {
            const int left = walkopt_touchdown[next] - k;
            swing[0] += (out.footsteps[0][0] - swing[0]) / left;
            swing[1] += (out.footsteps[0][1] - swing[1]) / left;
            if (left == 1) {
                footsteps[next][0] = out.footsteps[0][0];
                footsteps[next][1] = out.footsteps[0][1];
                footsteps[next][2] = out.theta[0];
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
