/*
 * Test harness for a generated PDC header (host and Cortex-M3 builds).
 * Compile with  -include <header.h> -include <vectors.h> -DPFX=<prefix> -DPFXU=<PREFIX>.
 * vectors.h defines  N_VECTORS, test_x[N_VECTORS][NX], test_z[N_VECTORS][NZ].
 * Output: first line "FLT_EVAL_METHOD <n>", then one line per vector with the IEEE bits of
 * u = <prefix>_control(x, z) and of <prefix>_control_reference(x, z), NU words each.
 */
#include <float.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define CONTROL CAT(PFX, _control)
#define CONTROL_REF CAT(PFX, _control_reference)
#define NU CAT(PFXU, _NU)

static unsigned long bits(float f)
{
    uint32_t w;
    memcpy(&w, &f, sizeof w);
    return (unsigned long)w;
}

int main(void)
{
    int k, i;
    float u[NU], v[NU];
    printf("FLT_EVAL_METHOD %d\n", (int)FLT_EVAL_METHOD);
    for (k = 0; k < N_VECTORS; ++k) {
        CONTROL(test_x[k], test_z[k], u);
        CONTROL_REF(test_x[k], test_z[k], v);
        for (i = 0; i < NU; ++i) {
            printf("%08lx ", bits(u[i]));
        }
        for (i = 0; i < NU; ++i) {
            printf(i + 1 < NU ? "%08lx " : "%08lx\n", bits(v[i]));
        }
    }
    printf("DONE %d\n", N_VECTORS);
    return 0;
}
