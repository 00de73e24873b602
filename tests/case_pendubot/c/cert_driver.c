/*
 * Driver of cases/pendubot/firmware/certified_step.c, host and Cortex-M3.
 * Compile with  -include <vectors.h>  defining N_STEPS, step_x[N_STEPS][8], step_theta[N_STEPS],
 * step_ref[N_STEPS][8]; for a delayed design's build (CERT_DELAYED) also SEQ_LEN: the steps are
 * sequences of SEQ_LEN consecutive samples, the memory reset at the start of each.
 * -DN_CALLS=<n> makes it a benchmark (-DBENCH_EMPTY skips the step).
 * Output: per step the IEEE bits of z[0..7], zeta, alpha[0..1], omega_ref[0..1], then DONE n.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "certified_step.h"

#ifdef CERT_DELAYED
#define STEP(k, r) cert_control_step(step_x[k], step_theta[k], step_ref[k], &mem, (r))
#else
#define STEP(k, r) cert_control_step(step_x[k], step_theta[k], step_ref[k], (r))
#endif

#ifdef N_CALLS
volatile float bench_out[2];

int main(void)
{
    cert_step_result r;
    int k;
#ifdef CERT_DELAYED
    cert_step_memory mem;
    cert_step_reset(&mem);
#endif
    memset(&r, 0, sizeof r);
    for (k = 0; k < N_CALLS; ++k) {
        const int i = k % N_STEPS;
#ifndef BENCH_EMPTY
        STEP(i, &r);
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
    cert_step_result r;
    int k, j;
#ifdef CERT_DELAYED
    cert_step_memory mem;
#endif
    for (k = 0; k < N_STEPS; ++k) {
#ifdef CERT_DELAYED
        if (k % SEQ_LEN == 0) {
            cert_step_reset(&mem);
        }
#endif
        STEP(k, &r);
        for (j = 0; j < CERT_NZS; ++j) {
            printf("%08lx ", bits(r.z[j]));
        }
        printf("%08lx %08lx %08lx %08lx %08lx\n", bits(r.zeta), bits(r.alpha[0]), bits(r.alpha[1]),
               bits(r.omega_ref[0]), bits(r.omega_ref[1]));
    }
    printf("DONE %d\n", N_STEPS);
    return 0;
}
#endif
