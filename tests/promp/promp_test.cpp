// promp/promp_test.cpp: tests of one ProMP — basis (S13), learning (S15, S16), marginal (S14) and the
// square-root conditioning on via-points (S19–S22) against the batch formula.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "prescient/core/numeric.hpp"
#include "prescient/promp/promp.hpp"
#include "promp_test_util.hpp"

namespace prescient::promp {
namespace {

using testing::random_prior;
using testing::relative_error;

using core::kNaN;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------------- basis (S13)

TEST(Basis, SumsToOneAndIsNonNegative) {
  for (int k : {2, 5, 20, 50, kMaxBasis}) {
    for (double width : {0.02, 0.05, 0.2, 1.0}) {
      const Basis basis{k, width};
      Eigen::VectorXd phi(k);
      for (int i = 0; i <= 1000; ++i) {
        const double v = i / 1000.0;
        basis.evaluate(v, phi);
        EXPECT_NEAR(phi.sum(), 1.0, 1e-12) << "K " << k << " h " << width << " v " << v;
        EXPECT_GE(phi.minCoeff(), 0.0) << "K " << k << " h " << width << " v " << v;
        ASSERT_TRUE(phi.allFinite());
      }
    }
  }
}

TEST(Basis, NarrowWidthFarFromEveryCentreStaysFinite) {
  // h much smaller than the centre spacing: every exp(-d^2 / 2h^2) underflows to 0 between two centres
  for (const Basis basis : {Basis{2, 0.01}, Basis{10, 0.001}}) {
    Eigen::VectorXd phi(basis.n_basis), dphi(basis.n_basis);
    for (int i = 0; i <= 1000; ++i) {
      const double v = i / 1000.0;
      basis.evaluate(v, phi);
      ASSERT_TRUE(phi.allFinite()) << "K " << basis.n_basis << " h " << basis.width << " v " << v;
      EXPECT_NEAR(phi.sum(), 1.0, 1e-12);
      basis.evaluate_derivative(v, dphi);
      ASSERT_TRUE(dphi.allFinite()) << "K " << basis.n_basis << " h " << basis.width << " v " << v;
    }
  }
}

TEST(Basis, PeaksAtItsCentres) {
  const Basis basis{11, 0.05};
  Eigen::VectorXd phi(11);
  for (int k = 0; k < 11; ++k) {
    basis.evaluate(k / 10.0, phi);
    Eigen::Index arg = -1;
    phi.maxCoeff(&arg);
    EXPECT_EQ(arg, k);
  }
  // symmetric about v = 0.5: phi_k(v) = phi_{K-1-k}(1 - v)
  Eigen::VectorXd a(11), b(11);
  basis.evaluate(0.13, a);
  basis.evaluate(0.87, b);
  EXPECT_LT((a - b.reverse()).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Basis, PhaseIsClampedOutsideUnitInterval) {
  const Basis basis{20, 0.05};
  Eigen::VectorXd at0(20), at1(20), phi(20);
  basis.evaluate(0.0, at0);
  basis.evaluate(1.0, at1);
  for (double v : {-1e-9, -0.3, -5.0, -1e300}) {
    basis.evaluate(v, phi);
    EXPECT_EQ(phi, at0) << v;
  }
  for (double v : {1.0 + 1e-9, 1.7, 12.0, 1e300}) {
    basis.evaluate(v, phi);
    EXPECT_EQ(phi, at1) << v;
  }
  // and the two ends differ (the clamp is not a constant)
  EXPECT_GT((at0 - at1).norm(), 0.5);
}

TEST(Basis, DerivativeMatchesCentralFiniteDifferences) {
  for (int k : {5, 20, 40}) {
    for (double width : {0.03, 0.05, 0.2}) {
      const Basis basis{k, width};
      Eigen::VectorXd d(k), plus(k), minus(k);
      const double step = 1e-6;
      for (int i = 1; i < 200; ++i) {
        const double v = i / 200.0;
        basis.evaluate_derivative(v, d);
        basis.evaluate(v + step, plus);
        basis.evaluate(v - step, minus);
        const Eigen::VectorXd fd = (plus - minus) / (2.0 * step);
        EXPECT_LT((d - fd).cwiseAbs().maxCoeff(), 1e-6) << "K " << k << " h " << width << " v " << v;
        // the weights sum to one at every phase, so their derivatives sum to zero
        EXPECT_NEAR(d.sum(), 0.0, 1e-9);
      }
      // a derivative that is not trivially zero
      basis.evaluate_derivative(0.37, d);
      EXPECT_GT(d.cwiseAbs().maxCoeff(), 0.1);
    }
  }
}

TEST(Basis, DerivativeIsZeroWhereThePhaseIsClamped) {
  const Basis basis{20, 0.05};
  Eigen::VectorXd d = Eigen::VectorXd::Constant(20, 7.0);
  for (double v : {0.0, 1.0, -0.5, 1.5}) {
    d.setConstant(7.0);
    basis.evaluate_derivative(v, d);
    EXPECT_EQ(d.cwiseAbs().maxCoeff(), 0.0) << v;
  }
}

TEST(Basis, MatrixStacksEvaluations) {
  const Basis basis{7, 0.1};
  const Eigen::VectorXd phases = Eigen::Vector4d(0.0, 0.25, 0.6, 1.3);
  const Eigen::MatrixXd m = basis.matrix(phases);
  ASSERT_EQ(m.rows(), 4);
  ASSERT_EQ(m.cols(), 7);
  Eigen::VectorXd phi(7);
  for (int i = 0; i < 4; ++i) {
    basis.evaluate(phases(i), phi);
    EXPECT_EQ(Eigen::VectorXd(m.row(i).transpose()), phi);
  }
}

// ----------------------------------------------------------------------------------------------- fit (S15, S16)

TEST(Fit, TrajectoryInTheBasisSpanIsReproduced) {
  const Basis basis{20, 0.05};
  std::mt19937 rng(3);
  const Eigen::VectorXd w_true = testing::random_weights(20, 1, rng).front();
  const Demo demo = testing::demo_from_weights(basis, w_true, 300);
  const Eigen::VectorXd w = fit_weights(basis, demo);
  EXPECT_LT((w - w_true).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((basis.matrix(demo.phase) * w - demo.value).cwiseAbs().maxCoeff(), 1e-8);
  // and between the samples
  const Eigen::VectorXd fine = Eigen::VectorXd::LinSpaced(1001, 0.0, 1.0);
  EXPECT_LT((basis.matrix(fine) * (w - w_true)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Fit, SmoothCurveOutsideTheSpanIsApproximated) {
  // a least-squares fit, not an interpolation: y = sin(2 pi v) is approximated to a few 1e-3
  const Basis basis{20, 0.05};
  Demo demo;
  demo.phase = Eigen::VectorXd::LinSpaced(250, 0.0, 1.0);
  demo.value = (2.0 * std::numbers::pi * demo.phase.array()).sin();
  const Eigen::VectorXd w = fit_weights(basis, demo);
  const double rms = std::sqrt((basis.matrix(demo.phase) * w - demo.value).squaredNorm() / 250.0);
  EXPECT_LT(rms, 5e-3);
}

TEST(Fit, MaximumLikelihoodMeanAndCovarianceOfDemonstrations) {
  const Basis basis{15, 0.06};
  std::mt19937 rng(11);
  const std::vector<Eigen::VectorXd> weights = testing::random_weights(15, 8, rng);
  std::vector<Demo> demos;
  // different sample counts per demonstration (the fit is per demonstration)
  for (std::size_t i = 0; i < weights.size(); ++i)
    demos.push_back(testing::demo_from_weights(basis, weights[i], 120 + 17 * static_cast<int>(i)));
  const ProMP p = fit(basis, demos, 2.5e-5);
  EXPECT_EQ(p.n_demos, 8);
  EXPECT_EQ(p.obs_noise_var, 2.5e-5);
  EXPECT_EQ(p.basis.n_basis, 15);
  EXPECT_EQ(p.basis.width, 0.06);

  // direct S16 from the per-demonstration S15 weights, 1/D normalisation
  Eigen::MatrixXd w(15, 8);
  for (int i = 0; i < 8; ++i) w.col(i) = fit_weights(basis, demos[static_cast<std::size_t>(i)]);
  const Eigen::VectorXd mean = w.rowwise().sum() / 8.0;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(15, 15);
  for (int i = 0; i < 8; ++i) cov += (w.col(i) - mean) * (w.col(i) - mean).transpose();
  cov /= 8.0;
  EXPECT_LT((p.mean_w - mean).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(relative_error(p.cov_w, cov), 1e-12);
  // not the unbiased 1/(D-1) estimate
  EXPECT_GT(relative_error(p.cov_w, cov * 8.0 / 7.0), 0.1);
  // and the fitted weights are the true ones
  for (int i = 0; i < 8; ++i) EXPECT_LT((w.col(i) - weights[static_cast<std::size_t>(i)]).norm(), 1e-8);

  // the factor is a lower Cholesky factor of cov + eps I, eps = kCovRegularizerRel * trace / K
  const double eps = kCovRegularizerRel * cov.trace() / 15.0;
  const Eigen::MatrixXd regularised = cov + eps * Eigen::MatrixXd::Identity(15, 15);
  EXPECT_LT(relative_error(p.cov_sqrt * p.cov_sqrt.transpose(), regularised), 1e-12);
  EXPECT_EQ(Eigen::MatrixXd(p.cov_sqrt.triangularView<Eigen::StrictlyUpper>()).cwiseAbs().maxCoeff(), 0.0);
  // the marginal (S14) at a phase: phi^T mu and sqrt(phi^T Sigma phi)
  Eigen::VectorXd phi(15);
  basis.evaluate(0.42, phi);
  EXPECT_NEAR(mean_at(p, 0.42), phi.dot(mean), 1e-12);
  EXPECT_NEAR(std_at(p, 0.42), std::sqrt(phi.dot(cov * phi)), 1e-12);
  // the std of the sample values at that phase (1/D) is the same thing
  Eigen::VectorXd samples(8);
  for (int i = 0; i < 8; ++i) samples(i) = phi.dot(weights[static_cast<std::size_t>(i)]);
  EXPECT_NEAR(std_at(p, 0.42), std::sqrt((samples.array() - samples.mean()).square().sum() / 8.0), 1e-9);
}

TEST(Fit, RejectsBadInput) {
  const Basis basis{10, 0.05};
  Demo good;
  good.phase = Eigen::VectorXd::LinSpaced(50, 0.0, 1.0);
  good.value = good.phase;
  EXPECT_THROW(fit(basis, {}, 1e-4), std::invalid_argument);
  EXPECT_THROW(fit(basis, {good}, 0.0), std::invalid_argument);
  EXPECT_THROW(fit(basis, {good}, -1.0), std::invalid_argument);
  EXPECT_THROW(fit(basis, {good}, kNaN), std::invalid_argument);
  EXPECT_THROW(fit(Basis{1, 0.05}, {good}, 1e-4), std::invalid_argument);
  EXPECT_THROW(fit(Basis{kMaxBasis + 1, 0.05}, {good}, 1e-4), std::invalid_argument);
  EXPECT_THROW(fit(Basis{10, 0.0}, {good}, 1e-4), std::invalid_argument);
  Demo mismatched = good;
  mismatched.value.resize(49);
  EXPECT_THROW(fit(basis, {good, mismatched}, 1e-4), std::invalid_argument);
  Demo empty;
  EXPECT_THROW(fit(basis, {empty}, 1e-4), std::invalid_argument);
  Demo nan = good;
  nan.value(7) = kNaN;
  EXPECT_THROW(fit(basis, {good, nan}, 1e-4), std::invalid_argument);
  EXPECT_NO_THROW(fit(basis, {good}, 1e-4));
}

TEST(Factorize, RejectsNonPsdAndAsymmetricCovariances) {
  ProMP p = random_prior(Basis{8, 0.1}, 20, 5);
  ProMP bad = p;
  bad.cov_w(0, 0) = -1.0;
  EXPECT_THROW(factorize(bad), std::invalid_argument);
  bad = p;
  bad.cov_w(1, 2) += 0.5;
  EXPECT_THROW(factorize(bad), std::invalid_argument);
  bad = p;
  bad.cov_w(3, 3) = kInf;
  EXPECT_THROW(factorize(bad), std::invalid_argument);
  bad = p;
  bad.mean_w.resize(7);
  EXPECT_THROW(factorize(bad), std::invalid_argument);
  // a zero covariance is PSD (every demonstration identical) and factorises
  ProMP zero = p;
  zero.cov_w.setZero();
  EXPECT_NO_THROW(factorize(zero));
  EXPECT_TRUE(zero.cov_sqrt.allFinite());
  // factorize rebuilds the factor fit computed
  ProMP again = p;
  again.cov_sqrt.setZero();
  factorize(again);
  EXPECT_LT(relative_error(again.cov_sqrt, p.cov_sqrt), 1e-14);
}

// ------------------------------------------------------------------------------------ conditioning (S19–S22)

// n random observations, positions and velocities mixed, phases in (0, 1)
std::vector<Observation> random_observations(int n, unsigned seed, double phase_rate = 0.4) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.01, 0.99), value(-1.0, 2.0);
  std::vector<Observation> out;
  for (int i = 0; i < n; ++i) {
    Observation o;
    o.phase = phase(rng);
    o.derivative_order = i % 3 == 2 ? 1 : 0;
    o.value = o.derivative_order == 0 ? value(rng) : 0.5 * value(rng);
    o.phase_rate = phase_rate;
    if (i % 5 == 4) o.noise_var = 3e-4;  // some explicit noise variances too
    out.push_back(o);
  }
  return out;
}

class ConditioningBatch : public ::testing::TestWithParam<int> {};

TEST_P(ConditioningBatch, IncrementalEqualsBatch) {
  const int n = GetParam();
  const ProMP prior = random_prior(Basis{20, 0.05}, 40, 17);
  const std::vector<Observation> obs = random_observations(n, 100 + static_cast<unsigned>(n));
  Posterior p = make_posterior(prior);
  for (const Observation& o : obs) ASSERT_EQ(condition(prior, p, o), ConditionStatus::kOk);
  EXPECT_EQ(p.n_observations, n);
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  const Posterior from = make_posterior(prior);
  condition_batch(prior, from, obs, mean, cov);
  const double mean_error = relative_error(p.mean_w, mean);
  const double cov_error = relative_error(covariance(p), cov);
  EXPECT_LT(mean_error, 1e-9) << "n " << n;
  EXPECT_LT(cov_error, 1e-9) << "n " << n;
  // the observations moved the distribution
  EXPECT_GT(relative_error(cov, covariance(from)), 0.01);
  testing::report("mean_rel_error", mean_error);
  testing::report("cov_rel_error", cov_error);
}

INSTANTIATE_TEST_SUITE_P(Promp, ConditioningBatch, ::testing::Values(1, 10, 300));

TEST(Conditioning, BatchFromAPosteriorContinuesIt) {
  // condition_batch starts from the given posterior, not the prior
  const ProMP prior = random_prior(Basis{20, 0.05}, 40, 21);
  const std::vector<Observation> obs = random_observations(30, 5);
  Posterior p = make_posterior(prior);
  for (int i = 0; i < 10; ++i) condition(prior, p, obs[static_cast<std::size_t>(i)]);
  const Posterior after10 = p;
  for (int i = 10; i < 30; ++i) condition(prior, p, obs[static_cast<std::size_t>(i)]);
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  condition_batch(prior, after10, std::vector<Observation>(obs.begin() + 10, obs.end()), mean, cov);
  EXPECT_LT(relative_error(p.mean_w, mean), 1e-9);
  EXPECT_LT(relative_error(covariance(p), cov), 1e-9);
}

TEST(Conditioning, PosteriorPassesThroughAViaPoint) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 30, 2);
  // the range of the prior mean over the phase
  double lo = kInf, hi = -kInf;
  for (int i = 0; i <= 100; ++i) {
    lo = std::min(lo, mean_at(prior, i / 100.0));
    hi = std::max(hi, mean_at(prior, i / 100.0));
  }
  const double range = hi - lo;
  ASSERT_GT(range, 0.1);
  for (double v : {0.0, 0.3, 0.61, 1.0}) {
    const double prior_std = std_at(prior, v);
    const double y = mean_at(prior, v) + 2.0 * prior_std;  // a via-point two prior std away
    Posterior p = make_posterior(prior);
    Observation o;
    o.phase = v;
    o.value = y;
    o.noise_var = 1e-8 * range * range;
    ASSERT_EQ(condition(prior, p, o), ConditionStatus::kOk);
    Eigen::VectorXd s1(20), s2(20);
    EXPECT_LT(std::abs(mean_at(p, prior.basis, v, s1) - y), 1e-3 * range) << v;
    EXPECT_LT(std_at(p, prior.basis, v, s1, s2), 0.1 * prior_std) << v;
    // far from the via-point the posterior keeps most of its spread
    const double far = v < 0.5 ? v + 0.5 : v - 0.5;
    EXPECT_GT(std_at(p, prior.basis, far, s1, s2), 0.3 * std_at(prior, far)) << v;
  }
}

TEST(Conditioning, PosteriorMeanAndStdMatchTheClosedForm) {
  // one observation: mean' = mean + C h (y - h^T mean) / (h^T C h + r), var'(v) = var(v) - (h^T C phi_v)^2 / a
  const ProMP prior = random_prior(Basis{12, 0.08}, 25, 8);
  const Eigen::MatrixXd c = prior.cov_sqrt * prior.cov_sqrt.transpose();
  Eigen::VectorXd h(12), phi(12);
  prior.basis.evaluate(0.35, h);
  prior.basis.evaluate(0.5, phi);
  const double a = h.dot(c * h) + prior.obs_noise_var;
  const double y = 1.7;
  Posterior p = make_posterior(prior);
  Observation o;
  o.phase = 0.35;
  o.value = y;
  condition(prior, p, o);
  const Eigen::VectorXd expected = prior.mean_w + c * h * (y - h.dot(prior.mean_w)) / a;
  EXPECT_LT((p.mean_w - expected).norm(), 1e-12 * expected.norm());
  Eigen::VectorXd s1(12), s2(12);
  const double var = phi.dot(c * phi) - std::pow(h.dot(c * phi), 2) / a;
  EXPECT_NEAR(std_at(p, prior.basis, 0.5, s1, s2), std::sqrt(var), 1e-10);
  EXPECT_NEAR(mean_at(p, prior.basis, 0.5, s1), phi.dot(expected), 1e-12);
}

TEST(Conditioning, ThousandChainedConditioningsStaySymmetricPositiveDefinite) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 40, 99);
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> phase(0.0, 1.0), value(-2.0, 3.0);
  std::vector<Observation> obs;
  for (int i = 0; i < 1000; ++i) {
    Observation o;
    o.phase = i % 2 == 0 ? 0.5 : phase(rng);  // half of them at the same phase
    if (i % 7 == 0) o.phase = 0.0;
    if (i % 11 == 0) o.phase = 1.0;
    o.derivative_order = i % 4 == 3 ? 1 : 0;
    o.phase_rate = 0.5;
    o.value = value(rng);
    obs.push_back(o);
  }
  Posterior p = make_posterior(prior);
  for (const Observation& o : obs) ASSERT_EQ(condition(prior, p, o), ConditionStatus::kOk);
  ASSERT_TRUE(p.cov_sqrt.allFinite());
  ASSERT_TRUE(p.mean_w.allFinite());
  const Eigen::MatrixXd cov = covariance(p);
  EXPECT_EQ((cov - cov.transpose()).cwiseAbs().maxCoeff(), 0.0);  // exactly symmetric
  const Eigen::LLT<Eigen::MatrixXd> llt(cov);
  EXPECT_EQ(llt.info(), Eigen::Success);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  Eigen::VectorXd mean;
  Eigen::MatrixXd batch;
  condition_batch(prior, make_posterior(prior), obs, mean, batch);
  const double cov_error = relative_error(cov, batch);
  EXPECT_LT(relative_error(p.mean_w, mean), 1e-6);
  EXPECT_LT(cov_error, 1e-6);
  testing::report("min_eigenvalue", eig.eigenvalues().minCoeff());
  testing::report("cov_rel_error", cov_error);
}

TEST(Conditioning, TheSamePhaseTenThousandTimesStaysPositiveDefinite) {
  // the worst case for the covariance form C - C h h^T C / a: one direction shrinks towards zero
  const ProMP prior = random_prior(Basis{20, 0.05}, 40, 4);
  Posterior p = make_posterior(prior);
  Observation o;
  o.phase = 0.3;
  o.value = 1.0;
  o.noise_var = 1e-10;
  for (int i = 0; i < 10000; ++i) ASSERT_EQ(condition(prior, p, o), ConditionStatus::kOk);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance(p));
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  Eigen::VectorXd s1(20), s2(20);
  EXPECT_NEAR(mean_at(p, prior.basis, 0.3, s1), 1.0, 1e-6);
  // var = r / n after n identical observations of a well-determined value: std ~ sqrt(1e-10 / 1e4) = 1e-7
  EXPECT_LT(std_at(p, prior.basis, 0.3, s1, s2), 1e-6);
}

TEST(Conditioning, PriorIsUnchanged) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 30, 6);
  const ProMP copy = prior;
  Posterior p = make_posterior(prior);
  EXPECT_EQ(p.mean_w, prior.mean_w);
  EXPECT_EQ(p.cov_sqrt, prior.cov_sqrt);
  EXPECT_EQ(p.n_observations, 0);
  for (const Observation& o : random_observations(50, 9)) condition(prior, p, o);
  EXPECT_EQ(prior.mean_w, copy.mean_w);
  EXPECT_EQ(prior.cov_w, copy.cov_w);
  EXPECT_EQ(prior.cov_sqrt, copy.cov_sqrt);
  EXPECT_NE(p.mean_w, prior.mean_w);
  // mean_at/std_at of the prior still give the prior marginal
  EXPECT_EQ(mean_at(prior, 0.4), mean_at(copy, 0.4));
  // reset goes back to the prior exactly
  reset(prior, p);
  EXPECT_EQ(p.mean_w, prior.mean_w);
  EXPECT_EQ(p.cov_sqrt, prior.cov_sqrt);
  EXPECT_EQ(p.n_observations, 0);
}

TEST(Conditioning, PosteriorMarginalOfAFreshPosteriorIsThePrior) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 30, 12);
  const Posterior p = make_posterior(prior);
  Eigen::VectorXd s1(20), s2(20);
  for (double v : {0.0, 0.2, 0.55, 1.0}) {
    EXPECT_NEAR(mean_at(p, prior.basis, v, s1), mean_at(prior, v), 1e-13);
    // the factor carries the regulariser eps ~ 1e-9 * mean variance: relative difference ~1e-9
    EXPECT_NEAR(std_at(p, prior.basis, v, s1, s2), std_at(prior, v), 1e-6 * std_at(prior, v));
  }
}

TEST(Conditioning, RankDeficientPriorConditionsFine) {
  // D = 3 demonstrations < K = 20: cov_w has rank D - 1 = 2
  const Basis basis{20, 0.05};
  const ProMP prior = random_prior(basis, 3, 31);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> prior_eig(prior.cov_w);
  const Eigen::VectorXd ev = prior_eig.eigenvalues();  // ascending
  EXPECT_GT(ev(19), 1e-3);
  EXPECT_GT(ev(18), 1e-3);
  EXPECT_LT(std::abs(ev(17)), 1e-12 * ev(19));
  ASSERT_TRUE(prior.cov_sqrt.allFinite());

  Posterior p = make_posterior(prior);
  // a via-point within the demonstrated variability: the mean can reach it
  const double v = 0.4;
  const double y = mean_at(prior, v) + 1.5 * std_at(prior, v);
  Observation o;
  o.phase = v;
  o.value = y;
  o.noise_var = 1e-10;
  ASSERT_EQ(condition(prior, p, o), ConditionStatus::kOk);
  for (const Observation& r : random_observations(40, 77)) ASSERT_EQ(condition(prior, p, r), ConditionStatus::kOk);
  ASSERT_TRUE(p.mean_w.allFinite());
  ASSERT_TRUE(p.cov_sqrt.allFinite());
  const Eigen::MatrixXd cov = covariance(p);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(cov).info(), Eigen::Success);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(cov).eigenvalues().minCoeff(), 0.0);
  Eigen::VectorXd mean;
  Eigen::MatrixXd batch;
  std::vector<Observation> all = {o};
  for (const Observation& r : random_observations(40, 77)) all.push_back(r);
  condition_batch(prior, make_posterior(prior), all, mean, batch);
  EXPECT_LT(relative_error(p.mean_w, mean), 1e-6);
  EXPECT_LT(relative_error(cov, batch), 1e-6);

  // one via-point only: passes through it
  Posterior q = make_posterior(prior);
  condition(prior, q, o);
  Eigen::VectorXd s1(20);
  EXPECT_NEAR(mean_at(q, basis, v, s1), y, 1e-3 * std_at(prior, v));
}

TEST(Conditioning, NonFiniteObservationIsRejectedAndLeavesThePosterior) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 30, 14);
  Posterior p = make_posterior(prior);
  for (const Observation& o : random_observations(5, 3)) condition(prior, p, o);
  const Eigen::VectorXd mean = p.mean_w;
  const Eigen::MatrixXd s = p.cov_sqrt;
  std::vector<Observation> bad(6);
  for (Observation& o : bad) o.phase = 0.5, o.value = 1.0;
  bad[0].value = kNaN;
  bad[1].value = kInf;
  bad[2].phase = kNaN;
  bad[3].phase_rate = kNaN, bad[3].derivative_order = 1;
  bad[4].noise_var = kNaN;
  bad[5].derivative_order = 2;  // neither position nor velocity
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_EQ(condition(prior, p, bad[i]), ConditionStatus::kNonFinite) << i;
    EXPECT_EQ(p.mean_w, mean) << i;
    EXPECT_EQ(p.cov_sqrt, s) << i;
    EXPECT_EQ(p.n_observations, 5) << i;
  }
  // a zero noise variance is degenerate, and changes nothing either
  Observation zero;
  zero.phase = 0.5;
  zero.value = 1.0;
  zero.noise_var = 0.0;
  EXPECT_EQ(condition(prior, p, zero), ConditionStatus::kDegenerate);
  EXPECT_EQ(p.mean_w, mean);
  EXPECT_EQ(p.cov_sqrt, s);
  EXPECT_EQ(p.n_observations, 5);
}

TEST(Conditioning, VelocityObservationSetsTheDerivativeOfTheMean) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 30, 15);
  const double rate = 0.5;  // T = 2 s
  const double v = 0.42;
  Eigen::VectorXd s1(20);
  auto velocity = [&](const Posterior& p) {  // d mean / dt by central differences of the phase
    const double d = 1e-5;
    return (mean_at(p, prior.basis, v + d, s1) - mean_at(p, prior.basis, v - d, s1)) / (2.0 * d) * rate;
  };
  Posterior p = make_posterior(prior);
  const double before = velocity(p);
  const double target = before + 1.5;  // 1.5 unit/s faster than the prior mean
  Observation o;
  o.phase = v;
  o.value = target;
  o.derivative_order = 1;
  o.phase_rate = rate;
  o.noise_var = 1e-8;
  ASSERT_EQ(condition(prior, p, o), ConditionStatus::kOk);
  EXPECT_NEAR(velocity(p), target, 1e-3);
  // the analytic derivative row gives the same thing
  Eigen::VectorXd dphi(20);
  prior.basis.evaluate_derivative(v, dphi);
  EXPECT_NEAR(rate * dphi.dot(p.mean_w), target, 1e-3);

  // the default velocity noise is the position noise over (0.1 s)^2: a larger residual than with 1e-8
  Posterior q = make_posterior(prior);
  o.noise_var = -1.0;
  condition(prior, q, o);
  Observation explicit_noise = o;
  explicit_noise.noise_var = prior.obs_noise_var / (kVelocityNoiseTime_s * kVelocityNoiseTime_s);
  Posterior q2 = make_posterior(prior);
  condition(prior, q2, explicit_noise);
  EXPECT_LT((q.mean_w - q2.mean_w).norm(), 1e-14 * q.mean_w.norm());
  EXPECT_LT(relative_error(q.cov_sqrt, q2.cov_sqrt), 1e-14);
}

TEST(Conditioning, DefaultPositionNoiseIsThePriors) {
  const ProMP prior = random_prior(Basis{20, 0.05}, 30, 16, 3e-3);
  Observation a;
  a.phase = 0.7;
  a.value = 0.2;
  Observation b = a;
  b.noise_var = 3e-3;
  Observation c = a;
  c.noise_var = 3e-5;
  Posterior pa = make_posterior(prior), pb = make_posterior(prior), pc = make_posterior(prior);
  condition(prior, pa, a);
  condition(prior, pb, b);
  condition(prior, pc, c);
  EXPECT_EQ(pa.mean_w, pb.mean_w);
  EXPECT_EQ(pa.cov_sqrt, pb.cov_sqrt);
  EXPECT_GT((pa.mean_w - pc.mean_w).norm(), 1e-6);
}

}  // namespace
}  // namespace prescient::promp
