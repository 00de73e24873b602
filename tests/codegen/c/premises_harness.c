/*
 * Test harness for the premise functions of a header generated from a sympy model.
 * Compile with  -include <header.h> -include <vectors.h> -DPFX=<prefix> -DPFXU=<PREFIX>.
 * vectors.h defines  N_VECTORS, test_x[N_VECTORS][NX] (test_z is not used).
 * Output: "FLT_EVAL_METHOD <n>", then per vector the IEEE bits of z = <prefix>_premises(x)
 * (NZ words) and of u = <prefix>_control_state(x) (NU words), then "DONE <N>".
 */
#include <float.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define PREMISES CAT(PFX, _premises)
#define CONTROL_STATE CAT(PFX, _control_state)
#define NU CAT(PFXU, _NU)
#define NZ CAT(PFXU, _NZ)

static unsigned long bits(float f)
{
    uint32_t w;
    memcpy(&w, &f, sizeof w);
    return (unsigned long)w;
}

int main(void)
{
    int k, i;
    float z[NZ], u[NU];
    (void)test_z;
    printf("FLT_EVAL_METHOD %d\n", (int)FLT_EVAL_METHOD);
    for (k = 0; k < N_VECTORS; ++k) {
        PREMISES(test_x[k], z);
        CONTROL_STATE(test_x[k], u);
        for (i = 0; i < NZ; ++i) {
            printf("%08lx ", bits(z[i]));
        }
        for (i = 0; i < NU; ++i) {
            printf(i + 1 < NU ? "%08lx " : "%08lx\n", bits(u[i]));
        }
    }
    printf("DONE %d\n", N_VECTORS);
    return 0;
}
