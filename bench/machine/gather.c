/* Throughput of an 8-lane gather of doubles (vgatherdpd zmm) against eight plain loads
 * assembled in a register (what cedem's `--fetch loads` does), from a 32 KiB array at
 * scattered indices, in TSC ticks per eight values. On CPUs whose microcode mitigates
 * Gather Data Sampling the gather costs several times the loads.
 * docs/performance.md, Levers (plain loads where they beat the gathers). */
#include <immintrin.h>
#include <stdio.h>
#include <x86intrin.h>

int main(void) {
    static double a[4096];
    static int idx[4096];
    for (int i = 0; i < 4096; i++) {
        a[i] = i * 0.5;
        idx[i] = (int)((i * 2654435761u) % 4096);
    }
    const long n = 20000000;
    __m512d g[4], l[4];
    for (int k = 0; k < 4; k++) g[k] = l[k] = _mm512_setzero_pd();
    unsigned long long t0 = __rdtsc();
    for (long k = 0; k < n; k++) {
        __m256i ix = _mm256_loadu_si256((const __m256i *)(idx + ((k * 8) & 4088)));
        g[k & 3] = _mm512_add_pd(g[k & 3], _mm512_i32gather_pd(ix, a, 8));
    }
    unsigned long long t1 = __rdtsc();
    for (long k = 0; k < n; k++) {
        const int *p = idx + ((k * 8) & 4088);
        __m128d q0 = _mm_set_pd(a[p[1]], a[p[0]]), q1 = _mm_set_pd(a[p[3]], a[p[2]]);
        __m128d q2 = _mm_set_pd(a[p[5]], a[p[4]]), q3 = _mm_set_pd(a[p[7]], a[p[6]]);
        __m512d v = _mm512_insertf64x2(_mm512_castpd128_pd512(q0), q1, 1);
        v = _mm512_insertf64x2(_mm512_insertf64x2(v, q2, 2), q3, 3);
        l[k & 3] = _mm512_add_pd(l[k & 3], v);
    }
    unsigned long long t2 = __rdtsc();
    double o[8], s = 0;
    for (int k = 0; k < 4; k++) {
        _mm512_storeu_pd(o, _mm512_sub_pd(g[k], l[k]));
        for (int j = 0; j < 8; j++) s += o[j];
    }
    printf("gather: %.1f TSC ticks per 8-lane vgatherdpd, %.1f per eight loads (difference %g)\n",
           (t1 - t0) / (double)n, (t2 - t1) / (double)n, s);
    return 0;
}
