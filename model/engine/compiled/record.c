/* The records' arithmetic in C: what the numpy statements of model/processes/weighted.py
 * and model/engine/outputs.py compute over every particle at each output time, here in
 * one pass each where numpy takes several; and the one product of kernel.c's time steps
 * that must round as numpy's (the catch rate, below).  Those numpy statements are the
 * reference; the tests (tests/engine/test_record_arithmetic.py) hold each record function
 * here to them bit for bit, and the mirror cases of tests/engine/test_compiled.py, which
 * require the same time steps on both kernels, hold the catch rate.
 *
 * Unlike kernel.c, this file is compiled without -ffast-math, with -ffp-contract=off
 * (build.py, record_flags()): every operation is IEEE's, in numpy's order, never fused
 * into a multiply-add nor reassociated, so each result rounds as numpy's does.  No
 * transcendental function is called here: numpy's (SIMD) cube roots and exponentials are
 * not libm's to the last bit.
 */
#include <stddef.h>
#include <stdint.h>

/* engine.catch_rate's product, in numpy's order: the time steps are cut where the catch
 * chance reaches catch_probability, so a rate a rounding off numpy's can add a step where a
 * scene ends on a step (kernel.c's -ffast-math reordered it once the zone factor joined). */
double masweep_catch_rate(double packing_fraction, double ball_radius, double zone_factor,
                          double alpha0, double coating_thickness, double density,
                          double collision_frequency, double powder_charge)
{
    const double pi = 3.141592653589793; /* np.pi */
    double trapped = packing_fraction * pi * ball_radius * (zone_factor * alpha0) * 2.0 *
                     coating_thickness * density;
    return collision_frequency * trapped / powder_charge;
}

/* numpy's pairwise sum of a[i] (`plain`), or of the products a[i] * b[i] (`products`:
 * numpy summing the array of products): DOUBLE_pairwise_sum of numpy/_core/src/umath/
 * loops_utils.h.src, blocks of up to 128 summed in eight running sums, halves above that.
 * One function for each term, without a test in its loops, so that they vectorise. */
#define PAIRWISE(name, TERM)                                                                  \
    static double name(const double *restrict a, const double *restrict b, int64_t n)        \
    {                                                                                         \
        (void)b;                                                                              \
        if (n < 8) {                                                                          \
            double sum = 0.0;                                                                 \
            for (int64_t i = 0; i < n; i++) sum += TERM(i);                                   \
            return sum;                                                                       \
        }                                                                                     \
        if (n <= 128) {                                                                       \
            double r[8];                                                                      \
            for (int j = 0; j < 8; j++) r[j] = TERM(j);                                       \
            int64_t i = 8;                                                                    \
            for (; i < n - (n % 8); i += 8)                                                   \
                for (int j = 0; j < 8; j++) r[j] += TERM(i + j);                              \
            double sum = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));   \
            for (; i < n; i++) sum += TERM(i);                                                \
            return sum;                                                                       \
        }                                                                                     \
        int64_t half = n / 2;                                                                 \
        half -= half % 8;                                                                     \
        return name(a, b, half) + name(a + half, b ? b + half : NULL, n - half);              \
    }
#define PLAIN(i) (a[i])
#define PRODUCT(i) (a[i] * b[i])
PAIRWISE(plain, PLAIN)
PAIRWISE(products, PRODUCT)

/* np.sum(a) (or np.sum(a * b)): the reduction starts from add's identity, 0.0, and adds
 * the pairwise sum of all n (a contiguous array is summed in one piece, whatever its size). */
static double numpy_sum(const double *a, const double *b, int64_t n)
{
    return 0.0 + (b ? products(a, b, n) : plain(a, NULL, n));
}

/* weighted.sums_of_products: out[j] = np.sum(a[j] * b[j]), or np.sum(a[j]) where b[j] is
 * NULL, for m pairs of arrays of n values. */
void masweep_sums(const double *const *a, const double *const *b, int64_t m, int64_t n,
                  double *out)
{
    for (int64_t j = 0; j < m; j++) out[j] = numpy_sum(a[j], b[j], n);
}

/* weighted.midpoints: (cumulative - 0.5 * weights) / cumulative[-1], each particle's
 * midpoint in the running sum of the sorted weights (kernel.c's sorted pass calls it). */
void record_midpoints(const double *weights, const double *cumulative, int64_t n, double *out)
{
    if (n < 1) return;
    const double total = cumulative[n - 1];
    for (int64_t i = 0; i < n; i++) out[i] = (cumulative[i] - 0.5 * weights[i]) / total;
}
