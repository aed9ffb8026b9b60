/* Throughput of the 8-lane square root and division (zmm): eight independent chains
 * of each, timed with rdtsc (TSC ticks per instruction; the TSC runs at the nominal
 * clock). docs/performance.md, What bounds a step. */
#include <immintrin.h>
#include <stdio.h>
#include <x86intrin.h>

int main(void) {
    __m512d a[8];
    for (int k = 0; k < 8; k++) a[k] = _mm512_set1_pd(1.0 + k * 0.1);
    const __m512d b = _mm512_set1_pd(1.0000001);
    const long n = 20000000;
    unsigned long long t0 = __rdtsc();
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) a[k] = _mm512_sqrt_pd(a[k]);
    unsigned long long t1 = __rdtsc();
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) a[k] = _mm512_div_pd(a[k], b);
    unsigned long long t2 = __rdtsc();
    double s = 0, o[8];
    for (int k = 0; k < 8; k++) {
        _mm512_storeu_pd(o, a[k]);
        s += o[0];
    }
    printf("divider: %.1f TSC ticks per 8-lane vsqrtpd, %.1f per vdivpd (checksum %g)\n",
           (t1 - t0) / (8.0 * n), (t2 - t1) / (8.0 * n), s);
    return 0;
}
