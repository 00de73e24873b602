/*
 * Driver of the example control step (cases/pendubot/firmware/control_step.c), host and M3.
 * Compile with  -include <step vectors.h>  defining N_STEPS, step_x[N_STEPS][PDC_NX],
 * step_xref[N_STEPS][PDC_NX], step_wheels[N_STEPS][2] (theta_R, theta_L).
 * -DN_CALLS=<n> turns it into a benchmark (no output; -DBENCH_EMPTY skips the step).
 * Output: one line per step with the IEEE bits of theta3, z[0..1], alpha[0..1], omega_ref[0..1].
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "control_step.h"

#ifdef N_CALLS
volatile float bench_out[7];

int main(void)
{
    pendubot_step_result r;
    int k;
    memset(&r, 0, sizeof r);
    for (k = 0; k < N_CALLS; ++k) {
        const int i = k % N_STEPS;
#ifndef BENCH_EMPTY
        pendubot_control_step(step_x[i], step_xref[i], step_wheels[i][0], step_wheels[i][1], &r);
#else
        (void)i;
#endif
        bench_out[0] = r.omega_ref[0];
        bench_out[1] = r.omega_ref[1];
    }
    return 0;
}
#else
static unsigned long bits(float f)
{
    uint32_t w;
    memcpy(&w, &f, sizeof w);
    return (unsigned long)w;
}

int main(void)
{
    pendubot_step_result r;
    int k;
    for (k = 0; k < N_STEPS; ++k) {
        pendubot_control_step(step_x[k], step_xref[k], step_wheels[k][0], step_wheels[k][1], &r);
        printf("%08lx %08lx %08lx %08lx %08lx %08lx %08lx\n", bits(r.theta3), bits(r.z[0]),
               bits(r.z[1]), bits(r.alpha[0]), bits(r.alpha[1]), bits(r.omega_ref[0]),
               bits(r.omega_ref[1]));
    }
    printf("DONE %d\n", N_STEPS);
    return 0;
}
#endif
