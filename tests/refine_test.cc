// Tests of graspflow::refine: classifiers' gradients, flows' stationary densities, MH, the
// baselines, budgets, determinism across thread counts and bad input.
#include "graspflow/refine/refine.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>

#include "graspflow/core/config.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/handover.h"
#include "graspflow/refine/output.h"
#include "test_support.h"

namespace graspflow::refine {
namespace {

// d(g) = a - b |t|^2: an analytic classifier of known logit (rotation-free).
class Quadratic : public Classifier {
 public:
  Quadratic(double a, double b) : a_(a), b_(b) {}
  std::string name() const override { return "quadratic"; }
  void evaluate(std::span<const Pose> X, std::span<const std::size_t>, const Scene&,
                ClassifierState*, std::span<double> logit,
                std::span<Tangent> gradient) const override {
    for (std::size_t k = 0; k < X.size(); ++k) {
      const Vec3 t = X[k].translation();
      logit[k] = a_ - b_ * t.squaredNorm();
      if (!gradient.empty()) {
        gradient[k].setZero();
        gradient[k].head<3>() = -2 * b_ * t;
      }
    }
  }

 private:
  double a_, b_;
};

// Central differences of a classifier's logit in the tangent space.
Tangent numeric_gradient(const Classifier& c, const Pose& X, const Scene& scene, double h) {
  Tangent g;
  for (int i = 0; i < 6; ++i) {
    Tangent e = Tangent::Zero();
    e[i] = h;
    g[i] = (c.logit(retract(X, e), scene) - c.logit(retract(X, -e), scene)) / (2 * h);
  }
  return g;
}

double kMarginFraction = 0.15;
// A grasp the arm reaches (from random joints within the limits, kept away from them).
Pose reachable_grasp(Rng& rng, const Scene& scene) {
  panda::Joints q;
  for (int i = 0; i < 7; ++i) {
    const auto idx = static_cast<std::size_t>(i);
    const double lo = panda::kJointMin[idx], hi = panda::kJointMax[idx],
                 m = kMarginFraction * (hi - lo);
    q[i] = rng.uniform(lo + m, hi - m);
  }
  return scene.X_OB * panda::forward_kinematics(q) * panda::flange_in_grasp().inverse();
}

Scene default_scene() {
  Scene scene;
  scene.X_OB = base_in_object(ExecutionConfig{});
  return scene;
}

TEST(RefineTangent, So3UpdatesStayOrthonormalOverThousandsOfSteps) {
  Rng rng(1, {0});
  Pose X = Pose::Identity();
  for (int i = 0; i < 20000; ++i) {
    Tangent xi;
    for (int j = 0; j < 6; ++j) xi[j] = rng.uniform(-0.7, 0.7);
    X = retract(X, xi);
  }
  EXPECT_LT(orthonormality_error(X.linear()), 1e-12);
}

TEST(RefineTangent, RetractIsARightPerturbation) {
  Rng rng(2, {0});
  Pose X = Pose::Identity();
  X.linear() = rng.rotation().toRotationMatrix();
  X.translation() = Vec3(0.1, -0.2, 0.3);
  Tangent xi;
  xi << 0.01, 0.02, -0.03, 0.2, -0.1, 0.3;
  const Pose Y = retract(X, xi);
  EXPECT_LT((Y.translation() - (X.translation() + xi.head<3>())).norm(), 1e-15);
  EXPECT_LT((Y.linear() - X.linear() * so3_exp(xi.tail<3>())).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(RefineClassifiers, ExecutionGradientMatchesCentralDifferences) {
  const ExecutionClassifier c{ExecutionConfig{}};
  const Scene scene = default_scene();
  Rng rng(3, {0});
  for (int trial = 0; trial < 100; ++trial) {
    const Pose X = reachable_grasp(rng, scene);
    Tangent g;
    const double d = c.logit(X, scene, &g);
    const Tangent fd = numeric_gradient(c, X, scene, 1e-6);
    EXPECT_LT((g - fd).norm(), 1e-4 * fd.norm()) << "trial " << trial << " d " << d << "\n"
                                                 << g.transpose() << "\n"
                                                 << fd.transpose();
  }
}

TEST(RefineClassifiers, ExecutionGradientNearJointLimits) {
  kMarginFraction = 0.0;
  const ExecutionClassifier c{ExecutionConfig{}};
  const Scene scene = default_scene();
  Rng rng(31, {0});
  int bad = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Pose X = reachable_grasp(rng, scene);
    Tangent g;
    c.logit(X, scene, &g);
    const Tangent fd = numeric_gradient(c, X, scene, 1e-6);
    if ((g - fd).norm() > 1e-4 * fd.norm()) ++bad;
  }
  kMarginFraction = 0.15;
  EXPECT_EQ(bad, 0);
}

TEST(RefineClassifiers, ExecutionUnreachablePenaltyGradientMatchesAndPointsBack) {
  const ExecutionClassifier c{ExecutionConfig{}};
  const Scene scene = default_scene();
  Rng rng(4, {0});
  for (int trial = 0; trial < 20; ++trial) {
    Pose X = reachable_grasp(rng, scene);
    // Push it out of reach: 0.5 to 1 m further from the base.
    const Vec3 away = (X.translation() - scene.X_OB.translation()).normalized();
    X.translation() += rng.uniform(0.5, 1.0) * away;
    ASSERT_FALSE(c.reachable(X, scene));
    Tangent g;
    const double d = c.logit(X, scene, &g);
    EXPECT_LT(d, -ExecutionConfig{}.C * ExecutionConfig{}.w_th);
    const Tangent fd = numeric_gradient(c, X, scene, 1e-6);
    EXPECT_LT((g - fd).norm(), 1e-4 * fd.norm()) << "trial " << trial;
    // The translation gradient points back towards the base.
    EXPECT_LT(g.head<3>().dot(away), 0.0);
  }
}

TEST(RefineClassifiers, ExecutionLogitAtTheReadyPose) {
  ExecutionConfig cfg;
  const ExecutionClassifier c{cfg};
  Scene scene;  // base at the object frame
  const Pose X_OG =
      panda::forward_kinematics(panda::ready_pose()) * panda::flange_in_grasp().inverse();
  // The best over the q7 sweep is at least the ready pose's own w = 0.080.
  const auto s = c.solve(ExecutionClassifier::flange_pose(X_OG, scene));
  ASSERT_TRUE(s.reachable);
  EXPECT_GE(s.w, panda::manipulability(panda::ready_pose()) - 1e-12);
  EXPECT_LT(s.w, 0.14);
  EXPECT_NEAR(c.logit(X_OG, scene), cfg.C * (s.w - cfg.w_th), 1e-12);
  // Its hand points down: the grasp frame's approach axis z is -z of the base.
  EXPECT_NEAR(X_OG.linear().col(2).z(), -1.0, 1e-12);
}

TEST(RefineClassifiers, HandoverGradientMatchesCentralDifferencesAndUnitsAreAsDocumented) {
  Rng rng(5, {0});
  const Vec3 centroid(0.02, -0.01, 0.03);
  for (const std::string form : {"relative", "literal"}) {
    for (double z : {0.0, 0.1}) {
      HandoverConfig cfg;
      cfg.form = form;
      cfg.point_z_m = z;
      const HandoverClassifier c(cfg, centroid);
      for (int trial = 0; trial < 20; ++trial) {
        Pose X = Pose::Identity();
        X.linear() = rng.rotation().toRotationMatrix();
        X.translation() = centroid + 0.1 * rng.direction() * rng.uniform();
        Tangent g;
        c.logit(X, Scene{}, &g);
        const Tangent fd = numeric_gradient(c, X, Scene{}, 1e-6);
        EXPECT_LT((g - fd).norm(), 1e-4 * fd.norm() + 1e-9) << form << " z " << z;
      }
    }
  }
  const HandoverClassifier c(HandoverConfig{}, centroid);
  Pose X = Pose::Identity();
  X.translation() = centroid + Vec3(0.04, 0, 0);  // 4 cm away: p = 1/2
  EXPECT_NEAR(c.logit(X, Scene{}), 0.0, 1e-12);
  X.translation() = centroid;
  EXPECT_NEAR(c.logit(X, Scene{}), -10.0, 1e-12);
  HandoverConfig literal;
  literal.form = "literal";
  X.translation() = centroid + Vec3(0.2, 0, 0);  // literal SI: boundary at sqrt(0.04) m
  EXPECT_NEAR(HandoverClassifier(literal, centroid).logit(X, Scene{}), 0.0, 1e-12);
}

TEST(RefineDrift, CompositeDriftsAreTheGradientsOfTheirObjectives) {
  // Two classifiers linear in the tangent: d_i(xi) = d_i + g_i . xi.
  const std::vector<double> d{0.7, -1.3};
  std::vector<Tangent> g(2);
  g[0] << 1, 2, 3, -1, 0.5, 0.2;
  g[1] << -2, 0.1, 0.4, 0.3, -0.7, 1.1;
  auto objective = [&](Drift drift, const Tangent& xi) {
    std::vector<double> di{d[0] + g[0].dot(xi), d[1] + g[1].dot(xi)};
    const double lp = composite_log_score(di);
    if (drift == Drift::kKl) return lp - std::log(-std::expm1(lp));
    return lp;  // logD
  };
  for (Drift drift : {Drift::kKl, Drift::kLogd}) {
    const Tangent v = composite_drift(drift, d, g);
    for (int i = 0; i < 6; ++i) {
      Tangent e = Tangent::Zero();
      e[i] = 1e-6;
      const double fd = (objective(drift, e) - objective(drift, -e)) / 2e-6;
      EXPECT_NEAR(v[i], fd, 1e-6 * std::max(1.0, std::abs(fd)));
    }
  }
  const double P = std::exp(composite_log_score(d));
  EXPECT_LT((composite_drift(Drift::kJs, d, g) - P * composite_drift(Drift::kKl, d, g)).norm(),
            1e-14);
  // One classifier: KL = g, logD = sigmoid(-d) g, JS = sigmoid(d) g.
  const std::vector<double> d1{0.4};
  const std::vector<Tangent> g1{g[0]};
  EXPECT_LT((composite_drift(Drift::kKl, d1, g1) - g[0]).norm(), 1e-12);
  EXPECT_LT((composite_drift(Drift::kLogd, d1, g1) - sigmoid(-0.4) * g[0]).norm(), 1e-12);
  EXPECT_LT((composite_drift(Drift::kJs, d1, g1) - sigmoid(0.4) * g[0]).norm(), 1e-12);
  // Saturated: all p_i = 1 in double precision; the KL drift stays finite.
  const std::vector<double> big{800, 900};
  EXPECT_TRUE(composite_drift(Drift::kKl, big, g).allFinite());
}

// Kolmogorov-Smirnov statistic of samples against a CDF.
double ks_statistic(std::vector<double> x, const std::function<double(double)>& cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double D = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double F = cdf(x[i]);
    D = std::max({D, std::abs(F - static_cast<double>(i) / n),
                  std::abs(static_cast<double>(i + 1) / n - F)});
  }
  return D;
}

// The CDF of a density on [-L, L] given up to a constant, by the trapezoidal rule.
std::function<double(double)> numeric_cdf(const std::function<double(double)>& density, double L) {
  const int m = 4000;
  auto xs = std::make_shared<std::vector<double>>(m + 1);
  auto F = std::make_shared<std::vector<double>>(m + 1, 0.0);
  const double h = 2 * L / m;
  double prev = density(-L);
  for (int i = 0; i <= m; ++i) (*xs)[static_cast<std::size_t>(i)] = -L + i * h;
  for (int i = 1; i <= m; ++i) {
    const double cur = density(-L + i * h);
    (*F)[static_cast<std::size_t>(i)] =
        (*F)[static_cast<std::size_t>(i - 1)] + 0.5 * h * (prev + cur);
    prev = cur;
  }
  const double total = F->back();
  for (double& f : *F) f /= total;
  return [xs, F, L, h](double x) {
    if (x <= -L) return 0.0;
    if (x >= L) return 1.0;
    const auto i = static_cast<std::size_t>((x + L) / h);
    const double u = (x - (*xs)[i]) / h;
    return (*F)[i] * (1 - u) + (*F)[std::min(i + 1, F->size() - 1)] * u;
  };
}

// Samples of the translation coordinates (x, y and z of every grasp: independent).
std::vector<double> coordinate_samples(const RefineResult& r) {
  std::vector<double> s;
  for (const Pose& X : r.X_OG)
    for (int j = 0; j < 3; ++j) s.push_back(X.translation()[j]);
  return s;
}

// The x-marginal of a density f(d(t)) on R^3 with d = a - b |t|^2:
// m(x) = pi int_0^inf f(a - b x^2 - b s) ds (s = y^2 + z^2).
std::function<double(double)> radial_marginal(const std::function<double(double)>& f, double a,
                                              double b) {
  return [=](double x) {
    const double c = a - b * x * x;
    const int m = 400;
    const double S = 10.0 / b;  // f is negligible beyond
    double sum = 0;
    for (int i = 0; i <= m; ++i) {
      const double s = S * i / m;
      sum += (i == 0 || i == m ? 0.5 : 1.0) * f(c - b * s);
    }
    return sum * S / m;
  };
}

constexpr double kA = 2.0, kB = 2.0, kGamma = 0.5;

RefineResult run_flow(Method method, std::size_t n, int iterations, std::uint64_t seed) {
  std::vector<Pose> X(n, Pose::Identity());
  const std::vector<ClassifierPtr> cs{std::make_shared<Quadratic>(kA, kB)};
  RefineOptions o;
  o.method = method;
  o.iterations = iterations;
  o.flow.eta_trans = 1e-3;
  o.flow.eta_rot = 1e-3;
  o.flow.gamma = kGamma;
  o.mh.translation_step_m = 0.4;
  o.seed = seed;
  o.threads = 2;
  return refine(X, cs, Scene{}, o);
}

const double kKsCritical = 1.95;  // alpha = 0.001: D > 1.95 / sqrt(n) rejects

TEST(RefineFlows, KlFlowSamplesFollowExpDOverGamma) {
  const RefineResult r = run_flow(Method::kKl, 2000, 2000, 11);
  const std::vector<double> s = coordinate_samples(r);
  const double crit = kKsCritical / std::sqrt(static_cast<double>(s.size()));
  // exp(d / gamma) = exp((a - b|t|^2) / gamma): each coordinate N(0, gamma / (2 b)).
  const double sd = std::sqrt(kGamma / (2 * kB));
  const double D =
      ks_statistic(s, [&](double x) { return 0.5 * std::erfc(-x / (sd * std::sqrt(2.0))); });
  EXPECT_LT(D, crit);
  // The test has power: the same samples reject logD's stationary density.
  const auto logd = numeric_cdf(
      radial_marginal([](double d) { return std::pow(sigmoid(d), 1 / kGamma); }, kA, kB), 3.0);
  EXPECT_GT(ks_statistic(s, logd), 2 * crit);
}

TEST(RefineFlows, LogDFlowSamplesFollowSigmoidDToTheOneOverGamma) {
  const RefineResult r = run_flow(Method::kLogd, 2000, 2000, 12);
  const std::vector<double> s = coordinate_samples(r);
  const double crit = kKsCritical / std::sqrt(static_cast<double>(s.size()));
  const auto logd = numeric_cdf(
      radial_marginal([](double d) { return std::pow(sigmoid(d), 1 / kGamma); }, kA, kB), 3.0);
  EXPECT_LT(ks_statistic(s, logd), crit);
  const double sd = std::sqrt(kGamma / (2 * kB));
  EXPECT_GT(ks_statistic(s, [&](double x) { return 0.5 * std::erfc(-x / (sd * std::sqrt(2.0))); }),
            2 * crit);
}

TEST(RefineMh, SamplesItsTargetAndKeepsAcceptedMoves) {
  const RefineResult r = run_flow(Method::kMh, 2000, 600, 13);
  const std::vector<double> s = coordinate_samples(r);
  const double crit = kKsCritical / std::sqrt(static_cast<double>(s.size()));
  // Target P = sigmoid(a - b|t|^2): x-marginal proportional to softplus(a - b x^2).
  const auto target = numeric_cdf([](double x) { return softplus(kA - kB * x * x); }, 4.0);
  EXPECT_LT(ks_statistic(s, target), crit);
  // Not the KL flow's density at gamma = 1/2 (power).
  const double sd = std::sqrt(kGamma / (2 * kB));
  EXPECT_GT(ks_statistic(s, [&](double x) { return 0.5 * std::erfc(-x / (sd * std::sqrt(2.0))); }),
            2 * crit);
  // Accepted moves are kept: poses moved, and the stored logits are those of the final poses.
  std::size_t moved = 0;
  const Quadratic q(kA, kB);
  for (std::size_t i = 0; i < r.n; ++i) {
    EXPECT_GT(r.accepted[i], 0);
    moved += r.X_OG[i].translation().norm() > 0;
    EXPECT_DOUBLE_EQ(r.logits[i], q.logit(r.X_OG[i], Scene{}));
    EXPECT_DOUBLE_EQ(r.final_score(i), sigmoid(r.logits[i]));
  }
  EXPECT_EQ(moved, r.n);
  EXPECT_EQ(r.used.value_evaluations, 2000 * 601);
  EXPECT_EQ(r.used.gradient_evaluations, 0);
}

TEST(RefineMh, AcceptedStateReplacesTheOldOne) {
  // A classifier that is better the further along +x: every move towards +x is accepted, so
  // after many iterations the grasps have moved far along +x.
  class Ramp : public Classifier {
   public:
    std::string name() const override { return "ramp"; }
    void evaluate(std::span<const Pose> X, std::span<const std::size_t>, const Scene&,
                  ClassifierState*, std::span<double> logit, std::span<Tangent>) const override {
      for (std::size_t k = 0; k < X.size(); ++k) logit[k] = -50.0 + 200.0 * X[k].translation().x();
    }
  };
  std::vector<Pose> X(64, Pose::Identity());
  const std::vector<ClassifierPtr> cs{std::make_shared<Ramp>()};
  RefineOptions o;
  o.method = Method::kMh;
  o.iterations = 200;
  const RefineResult r = refine(X, cs, Scene{}, o);
  for (std::size_t i = 0; i < r.n; ++i) {
    // Written back, accepted moves accumulate (about +5 mm per iteration); had they
    // been dropped, every grasp would still be at x = 0.
    EXPECT_GT(r.X_OG[i].translation().x(), 0.2);
    EXPECT_GT(r.final_score(i), r.score(i, 0));
  }
}

TEST(RefineGradient, TranslationStepIsCappedAt1cm) {
  std::vector<Pose> X(8, Pose::Identity());
  for (std::size_t i = 0; i < X.size(); ++i) X[i].translation() = Vec3(0.5 + 0.1 * i, 0.2, -0.1);
  const std::vector<ClassifierPtr> cs{std::make_shared<Quadratic>(kA, 100.0)};
  RefineOptions o;
  o.method = Method::kGradient;
  o.iterations = 5;
  const RefineResult r = refine(X, cs, Scene{}, o);
  for (std::size_t i = 0; i < X.size(); ++i) {
    const double moved = (r.X_OG[i].translation() - X[i].translation()).norm();
    EXPECT_NEAR(moved, 0.05, 1e-12);  // 5 capped steps straight towards the optimum
    EXPECT_GT(r.final_score(i), r.score(i, 0));
  }
}

TEST(RefineFlows, FreezingStopsGraspsAboveTheScore) {
  std::vector<Pose> X(20, Pose::Identity());
  for (std::size_t i = 10; i < 20; ++i) X[i].translation() = Vec3(1, 0, 0);  // P = sigmoid(-1)
  const std::vector<ClassifierPtr> cs{std::make_shared<Quadratic>(kA, kB)};
  RefineOptions o;
  o.method = Method::kKl;
  o.iterations = 10;
  o.flow.freeze_above = 0.6;  // sigmoid(1) = 0.73 at the origin
  const RefineResult r = refine(X, cs, Scene{}, o);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(r.frozen[i], 1);
    EXPECT_TRUE(r.X_OG[i].isApprox(X[i], 0.0));
  }
  for (std::size_t i = 10; i < 20; ++i) EXPECT_FALSE(r.X_OG[i].isApprox(X[i], 1e-9));
  // 20 initial gradient evaluations, then 10 grasps x 9 gradient + 10 value.
  EXPECT_EQ(r.used.gradient_evaluations, 20 + 10 * 9);
  EXPECT_EQ(r.used.value_evaluations, 10);
}

std::vector<Pose> tabletop_grasps(std::size_t n, std::uint64_t seed) {
  const Scene scene = default_scene();
  Rng rng(seed, {0});
  std::vector<Pose> X;
  for (std::size_t i = 0; i < n; ++i) {
    Pose g = Pose::Identity();
    g.linear() = rng.rotation().toRotationMatrix();
    g.translation() = Vec3(rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), rng.uniform(0, 0.2));
    X.push_back(i % 2 ? g : reachable_grasp(rng, scene));
  }
  return X;
}

std::vector<ClassifierPtr> execution_and_handover() {
  RefineConfig cfg;
  return make_classifiers({"execution", "handover"}, cfg, nullptr, Vec3(0.05, 0.0, 0.0));
}

TEST(RefineDeterminism, SameSeedSameResultForOneAndTwoThreads) {
  const std::vector<Pose> X = tabletop_grasps(48, 21);
  const auto cs = execution_and_handover();
  for (Method m : {Method::kKl, Method::kLogd, Method::kJs, Method::kMh, Method::kGradient}) {
    RefineOptions o;
    o.method = m;
    o.iterations = 4;
    o.flow.eta_trans = 1e-4;
    o.flow.eta_rot = 1e-3;
    o.flow.gamma = 1e-3;
    o.seed = 99;
    o.threads = 1;
    const RefineResult a = refine(X, cs, default_scene(), o);
    o.threads = 2;
    const RefineResult b = refine(X, cs, default_scene(), o);
    ASSERT_EQ(a.scores.size(), b.scores.size());
    EXPECT_EQ(a.scores, b.scores) << method_name(m);
    EXPECT_EQ(a.logits, b.logits) << method_name(m);
    for (std::size_t i = 0; i < a.n; ++i)
      EXPECT_TRUE(a.X_OG[i].matrix() == b.X_OG[i].matrix()) << method_name(m) << " grasp " << i;
    o.seed = 100;
    const RefineResult c = refine(X, cs, default_scene(), o);
    if (m != Method::kGradient) {
      EXPECT_NE(a.scores, c.scores) << method_name(m);
    }
  }
}

TEST(RefineFlows, KlRefinementRaisesExecutionAndHandoverScores) {
  const std::vector<Pose> X = tabletop_grasps(64, 22);
  const auto cs = execution_and_handover();
  RefineOptions o;
  o.method = Method::kKl;
  o.iterations = 30;
  o.flow.eta_trans = 1e-4;
  o.flow.eta_rot = 1e-3;
  o.flow.gamma = 1e-5;
  const RefineResult r = refine(X, cs, default_scene(), o);
  double before = 0, after = 0;
  for (std::size_t i = 0; i < r.n; ++i) {
    before += r.score(i, 0);
    after += r.final_score(i);
  }
  EXPECT_GT(after, before + 0.05 * static_cast<double>(r.n));
}

TEST(RefineBudget, MhGivenTheFlowsEvaluationBudgetStopsWithinIt) {
  const auto X = std::vector<Pose>(100, Pose::Identity());
  const std::vector<ClassifierPtr> cs{std::make_shared<Quadratic>(kA, kB)};
  RefineOptions o;
  o.method = Method::kKl;
  o.iterations = 50;
  const RefineResult flow = refine(X, cs, Scene{}, o);
  EXPECT_EQ(flow.used.gradient_evaluations, 100 * 50);
  EXPECT_EQ(flow.used.value_evaluations, 100);
  o.method = Method::kMh;
  o.iterations = 1000;
  o.budget = matched_budget(flow.used, "evaluations");
  const RefineResult mh = refine(X, cs, Scene{}, o);
  EXPECT_EQ(mh.stop_reason, "evaluation budget");
  EXPECT_EQ(mh.used.total_evaluations(), flow.used.total_evaluations());
  EXPECT_EQ(mh.iterations, 50);
  EXPECT_EQ(mh.scores.size(), 100u * 51u);
  // A time budget stops a long run, and not before the budget is all but spent: it stops when
  // half an iteration more, at the mean pace, would overrun. (An upper bound on the time would
  // measure the machine, not the budget.)
  o.budget = {};
  o.budget.max_wall_s = 0.05;
  o.iterations = 100000000;
  const RefineResult timed = refine(X, cs, Scene{}, o);
  EXPECT_EQ(timed.stop_reason, "time budget");
  EXPECT_GT(timed.iterations, 1);
  EXPECT_GT(timed.used.wall_s * (1 + 0.5 / timed.iterations), o.budget.max_wall_s);
  EXPECT_LT(timed.iterations, o.iterations);
  EXPECT_THROW_MESSAGE(matched_budget(flow.used, "flops"), "unknown budget kind 'flops'",
                       "known: time, evaluations");
}

TEST(RefineBadInput, IsRejectedWithClearErrors) {
  const std::vector<ClassifierPtr> cs{std::make_shared<Quadratic>(kA, kB)};
  RefineOptions o;
  std::vector<Pose> X(3, Pose::Identity());
  EXPECT_THROW_MESSAGE(refine(std::vector<Pose>{}, cs, Scene{}, o), "grasps", "batch is empty");
  X[1].translation().x() = std::nan("");
  EXPECT_THROW_MESSAGE(refine(X, cs, Scene{}, o), "grasp 1");  // a NaN
  X[1] = Pose::Identity();
  X[2].linear()(0, 1) = 0.1;  // not orthonormal
  EXPECT_THROW_MESSAGE(refine(X, cs, Scene{}, o), "grasp 2", "not orthonormal");
  X[2] = Pose::Identity();
  EXPECT_NO_THROW(refine(X, cs, Scene{}, o));
  // Each bad option is named as refine.yaml names it (a method's by its section), with its value.
  struct Case {
    std::function<void(RefineOptions&)> set;
    std::string field, problem;
  };
  for (const Case& c : std::vector<Case>{
           {[](RefineOptions& p) { p.iterations = 0; }, "iterations: ", "must be >= 1, got 0"},
           {[](RefineOptions& p) { p.flow.eta_trans = 0; }, "flow.eta_trans", "must be > 0, got 0"},
           {[](RefineOptions& p) { p.flow.eta_rot = -1e-3; }, "flow.eta_rot", "got -0.001"},
           {[](RefineOptions& p) { p.mh.translation_step_m = 0; }, "mh.translation_step_m",
            "must be > 0"},
           {[](RefineOptions& p) { p.gradient.max_translation_step_m = -1; },
            "gradient.max_translation_step_m", "got -1"},
           {[](RefineOptions& p) { p.threads = 0; }, "threads: ", "must be >= 1, got 0"},
           {[](RefineOptions& p) { p.budget.max_evaluations = -5; },
            "budget.max_evaluations: ", "must be >= 0, got -5"},
           {[](RefineOptions& p) { p.budget.max_wall_s = std::nan(""); },
            "budget.max_wall_s: ", "must be >= 0, got nan"}}) {
    SCOPED_TRACE(c.field);
    RefineOptions bad;
    c.set(bad);
    EXPECT_THROW_MESSAGE(refine(X, cs, Scene{}, bad), c.field, c.problem);
  }
  EXPECT_THROW_MESSAGE(parse_method("langevin"), "method", "unknown method 'langevin'", "known: ");
  EXPECT_THROW_MESSAGE(make_classifiers({"stability"}, RefineConfig{}, nullptr), "classifiers",
                       "unknown classifier 'stability'");
  EXPECT_THROW_MESSAGE(make_classifiers({"execution", "execution"}, RefineConfig{}, nullptr),
                       "classifiers", "'execution' is named twice");
  EXPECT_THROW_MESSAGE(make_classifiers({"handover"}, RefineConfig{}, nullptr), "classifiers",
                       "handover classifier needs an object");
  EXPECT_THROW_MESSAGE(make_classifiers({}, RefineConfig{}, nullptr), "classifiers",
                       "no classifier named");
  RefineConfig bad_cfg;
  bad_cfg.flow.eta_trans = 0;
  EXPECT_THROW_MESSAGE(options_from_config(bad_cfg, 0, 1), "flow.eta_trans", "must be > 0, got 0");
}

TEST(RefineBadInput, AllUnreachableBasePoseIsDetectedAndPenalised) {
  ExecutionConfig cfg;
  cfg.object_position_in_base_m = {3.0, 0.0, 0.0};  // 3 m away
  const ExecutionClassifier c(cfg);
  Scene scene;
  scene.X_OB = base_in_object(cfg);
  const std::vector<Pose> X = tabletop_grasps(16, 23);
  for (const Pose& g : X) {
    EXPECT_FALSE(c.reachable(g, scene));
    Tangent grad;
    EXPECT_LT(c.logit(g, scene, &grad), -cfg.C * cfg.w_th);
    // Back towards the base (which is at -x from the object).
    EXPECT_LT(grad[0], 0.0);
  }
}

TEST(RefineOutput, AllUnreachableBasePoseIsReportedInTheOutput) {
  RefineConfig cfg;
  cfg.execution.object_position_in_base_m = {0.0, 3.0, 0.0};
  cfg.iterations = 2;
  Scene scene;
  scene.X_OB = base_in_object(cfg.execution);
  const auto cs = make_classifiers({"execution", "handover"}, cfg, nullptr, Vec3::Zero());
  const std::vector<Pose> X = tabletop_grasps(8, 24);
  const RefineReport rep = refine_with_report(X, cs, scene, options_from_config(cfg, 1, 2), cfg);
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_CONTAINS(rep.warnings[0], "all 8 initial grasps are unreachable");
  const testing::TempDir dir;
  const auto path = dir / "unreachable.h5";
  write_refine_file(path, rep);
  const h5::File f = h5::File::open_read(path);
  EXPECT_EQ(h5::attr_int(f.root(), "all_unreachable_initial"), 1);
  EXPECT_CONTAINS(h5::attr_string(f.root(), "warnings"), "unreachable");
  EXPECT_EQ(h5::read<std::uint8_t>(f.root(), "reachable_initial"), std::vector<std::uint8_t>(8, 0));
  // A reachable placement: no warning.
  const RefineConfig ok;
  scene.X_OB = base_in_object(ok.execution);
  const RefineReport good = refine_with_report(X, cs, scene, options_from_config(cfg, 1, 2), ok);
  EXPECT_TRUE(good.warnings.empty());
}

TEST(RefineOutput, FileHoldsTheResultAndIsAtomic) {
  const testing::TempDir dir;
  const auto path = dir / "out.h5";
  const std::vector<Pose> X(5, Pose::Identity());
  const std::vector<ClassifierPtr> cs{std::make_shared<Quadratic>(kA, kB)};
  RefineOptions o;
  o.iterations = 3;
  RefineReport rep;
  rep.initial = X;
  rep.result = refine(X, cs, Scene{}, o);
  rep.classifier_names = {"quadratic"};
  rep.method = "kl";
  rep.reachable_initial = std::vector<std::uint8_t>(5, 0);
  rep.warnings = {"every initial grasp is unreachable"};
  rep.config_yaml = config_to_yaml(RefineConfig{});
  write_refine_file(path, rep);
  EXPECT_EQ(objects::read_grasp_poses(path).size(), 5u);
  const h5::File f = h5::File::open_read(path);
  std::vector<hsize_t> shape;
  const auto scores = h5::read<double>(f.root(), "scores", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{5, 4}));
  EXPECT_EQ(h5::attr_int(f.root(), "all_unreachable_initial"), 1);
  EXPECT_EQ(h5::attr_int(f.root(), "gradient_evaluations"), rep.result.used.gradient_evaluations);
  EXPECT_EQ(read_compute_used(path).value_evaluations, 5);
  // An inconsistent report leaves no file behind.
  rep.classifier_names.clear();
  const auto bad = dir / "bad.h5";
  // A bug's message, but one that says which counts disagree.
  EXPECT_THROW_MESSAGE(write_refine_file(bad, rep), bad.string(), "inconsistent refine report",
                       "0 classifier names", "5 grasps x 1 classifiers");
  EXPECT_FALSE(std::filesystem::exists(bad));
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_NOT_CONTAINS(e.path().string(), ".tmp.");
}

TEST(RefineConfigFile, ConfigsRefineYamlHoldsExactlyTheDefaults) {
  const auto loaded = load_config<RefineConfig>(GRASPFLOW_SOURCE_DIR "/configs/refine.yaml");
  EXPECT_EQ(config_to_yaml(loaded), config_to_yaml(RefineConfig{}));
}

}  // namespace
}  // namespace graspflow::refine
