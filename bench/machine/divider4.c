/* Throughput of the 4-lane square root and division (ymm, AVX2 machines) and of the
 * scalar ones: eight independent chains of each, timed with rdtsc (TSC ticks per
 * instruction; the TSC runs at the nominal clock). docs/performance.md, What bounds
 * a step. */
#include <immintrin.h>
#include <stdio.h>
#include <x86intrin.h>

int main(void) {
    __m256d a[8];
    double x[8];
    for (int k = 0; k < 8; k++) a[k] = _mm256_set1_pd(1.0 + k * 0.1), x[k] = 1.0 + k * 0.1;
    const __m256d b = _mm256_set1_pd(1.0000001);
    const long n = 20000000;
    unsigned long long t0 = __rdtsc();
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) a[k] = _mm256_sqrt_pd(a[k]);
    unsigned long long t1 = __rdtsc();
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) a[k] = _mm256_div_pd(a[k], b);
    unsigned long long t2 = __rdtsc();
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) x[k] = _mm_cvtsd_f64(_mm_sqrt_sd(_mm_set_sd(x[k]), _mm_set_sd(x[k])));
    unsigned long long t3 = __rdtsc();
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) x[k] = x[k] / 1.0000001;
    unsigned long long t4 = __rdtsc();
    double s = 0, o[4];
    for (int k = 0; k < 8; k++) {
        _mm256_storeu_pd(o, a[k]);
        s += o[0] + x[k];
    }
    printf("divider: %.1f TSC ticks per 4-lane vsqrtpd, %.1f per vdivpd; scalar %.1f per "
           "vsqrtsd, %.1f per vdivsd (checksum %g)\n",
           (t1 - t0) / (8.0 * n), (t2 - t1) / (8.0 * n), (t3 - t2) / (8.0 * n),
           (t4 - t3) / (8.0 * n), s);
    return 0;
}
