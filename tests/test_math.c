/* Special functions against mpmath reference values (tests/gen_math_ref.py). */
#include <math.h>

#include "internal.h"
#include "check.h"

/* rounding of the build's real type: the float build checks at its precision */
#define REAL_TOL(double_tol, float_tol) (sizeof(hdp_real) == 8 ? (double_tol) : (float_tol))

static const double ref[][3] = {
    /* x, digamma(x), lgamma(x) */
    {1e-08, -1.0000000057721564636e+8, 1.8420680738180208884e+1},
    {0.001, -1.0005755719318102797e+3, 6.9071788853838536617},
    {0.01, -1.0056088545786867242e+2, 4.5994798780420217016},
    {0.10000000000000001, -1.0423754940411076232e+1, 2.252712651734205902},
    {0.25, -4.2274535333762654081, 1.2880225246980774574},
    {0.5, -1.9635100260214234794, 5.7236494292470008707e-1},
    {0.75, -1.0858608797864721696, 2.0328095143129537148e-1},
    {1.25, -2.2745353337626540809e-1, -9.8271836421813161464e-2},
    {1.75, 2.4747245354686116371e-1, -8.4401121020485555958e-2},
    {2.5, 7.0315664064524318723e-1, 2.8468287047291915963e-1},
    {3, 9.2278433509846713939e-1, 6.9314718055994530942e-1},
    {4.5, 1.3888709263595289015, 2.4537365708424422205},
    {7.25, 1.9104535268837360284, 7.0521854507385394449},
    {9.9900000000000002, 2.250700372831201122, 1.277931521435019336e+1},
    {10, 2.2517525890667211076, 1.2801827480081469611e+1},
    {12.5, 2.4851956512749120482, 1.8734347511936445702e+1},
    {33.299999999999997, 3.4904672385202427773, 8.2603723581654943008e+1},
    {100, 4.6001618527380874002, 3.5913420536957539878e+2},
    {1234.5, 7.1180162318279978433, 7.5505509010778948957e+3},
    {100000, 1.1512920464961895087e+1, 1.0512877089736568949e+6},
    {100000000, 1.8420680738952365464e+1, 1.7420680661038347093e+9},
};

static double rel_err(double got, double want)
{
    return fabs(got - want) / fabs(want);
}

static void digamma_matches_reference(void)
{
    for (unsigned i = 0; i < sizeof ref / sizeof ref[0]; i++) {
        const double e = rel_err(hdpi_digamma(ref[i][0]), ref[i][1]);
        CHECK_MSG(e < 1e-10, "digamma(%.17g): relative error %.3g", ref[i][0], e);
    }
}

static void lgamma_matches_reference(void)
{
    for (unsigned i = 0; i < sizeof ref / sizeof ref[0]; i++) {
        const double e = rel_err(hdpi_lgamma(ref[i][0]), ref[i][2]);
        CHECK_MSG(e < 1e-10, "lgamma(%.17g): relative error %.3g", ref[i][0], e);
    }
}

static void logsumexp_is_stable_and_exact(void)
{
    /* log(e^1000 + e^1000) = 1000 + log 2, which a naive sum overflows */
    const double tol = REAL_TOL(1e-14, 1e-6);
    const hdp_real big[2] = {1000, 1000};
    CHECK(rel_err(hdpi_logsumexp(big, 2), 1000.0 + log(2.0)) < tol);
    const hdp_real small[3] = {-1000, -1001, -1002};
    const double want = -1000.0 + log(1.0 + exp(-1.0) + exp(-2.0));
    CHECK(rel_err(hdpi_logsumexp(small, 3), want) < tol);
    const hdp_real mixed[3] = {0.5, -2.25, 3.0};
    const double want_mixed = log(exp(0.5) + exp(-2.25) + exp(3.0)); /* 3.0844... */
    CHECK(rel_err(hdpi_logsumexp(mixed, 3), want_mixed) < tol);
}

static void log_normalize_gives_a_distribution(void)
{
    hdp_real x[4] = {-700, -701, -699.5, -720}, px[4];
    hdpi_log_normalize(x, 4, px);
    double sum = 0;
    for (int i = 0; i < 4; i++)
        sum += exp(x[i]);
    CHECK_MSG(fabs(sum - 1.0) < REAL_TOL(1e-12, 1e-3), "sum %.17g", sum); /* ulp(700) limits it */
    /* and the distribution itself, from the same exponentials */
    hdp_real y[4] = {-700, -701, -699.5, -720}, p[4];
    hdpi_log_normalize(y, 4, p);
    for (int i = 0; i < 4; i++)
        CHECK_MSG(fabs(p[i] - exp(x[i])) < REAL_TOL(1e-12, 1e-3) && y[i] == x[i], "p[%d] %.17g, exp(x) %.17g", i,
                  p[i], exp(x[i]));
}

static void stick_expectations_match_definition(void)
{
    const hdp_real p[2] = {2.0, 3.0}, q[2] = {1.5, 0.5};
    hdp_real e[3];
    hdpi_expect_log_sticks(p, q, 3, e);
    const double lw0 = hdpi_digamma(2.0) - hdpi_digamma(3.5), l1w0 = hdpi_digamma(1.5) - hdpi_digamma(3.5);
    const double lw1 = hdpi_digamma(3.0) - hdpi_digamma(3.5), l1w1 = hdpi_digamma(0.5) - hdpi_digamma(3.5);
    const double tol = REAL_TOL(1e-15, 1e-6);
    CHECK(fabs(e[0] - lw0) < tol);
    CHECK(fabs(e[1] - (lw1 + l1w0)) < tol);
    CHECK(fabs(e[2] - (l1w0 + l1w1)) < tol);
}

static void crc32_matches_the_check_value(void)
{
    CHECK(hdpi_crc32("123456789", 9) == 0xCBF43926u);
}

int main(void)
{
    RUN(digamma_matches_reference);
    RUN(lgamma_matches_reference);
    RUN(logsumexp_is_stable_and_exact);
    RUN(log_normalize_gives_a_distribution);
    RUN(stick_expectations_match_definition);
    RUN(crc32_matches_the_check_value);
    CHECK_EXIT();
}
