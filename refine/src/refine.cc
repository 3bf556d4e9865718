#include "graspflow/refine/refine.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <numeric>
#include <optional>
#include <set>
#include <type_traits>
#include <utility>

#include "graspflow/core/enum_names.h"
#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/handover.h"

namespace graspflow::refine {

namespace {

// Every method and its name (printed in reports and parsed from configs and --method).
constexpr auto kMethodNames = enum_names<Method>({
    {Method::kKl, "kl"},
    {Method::kLogd, "logd"},
    {Method::kJs, "js"},
    {Method::kMh, "mh"},
    {Method::kGradient, "gradient"},
});
static_assert(kMethodNames.unique());

}  // namespace

Method parse_method(std::string_view name) {
  if (const std::optional<Method> method = kMethodNames.parse(name)) return *method;
  fail("method", "unknown method '{}' (known: {})", name, kMethodNames.joined(", "));
}

std::string method_name(Method method) { return kMethodNames.name(method); }

Budget matched_budget(const ComputeUsed& used, std::string_view by) {
  Budget b;
  if (by == "time")
    b.max_wall_s = used.wall_s;
  else if (by == "evaluations")
    b.max_evaluations = used.total_evaluations();
  else
    fail("matched budget", "unknown budget kind '{}' (known: time, evaluations)", by);
  return b;
}

RefineOptions options_from_config(const RefineConfig& config, std::uint64_t seed, int threads) {
  validate_config(config);
  RefineOptions o;
  o.method = parse_method(config.method);
  o.iterations = config.iterations;
  o.flow = config.flow;
  o.mh = config.mh;
  o.gradient = config.gradient;
  o.budget = {config.budget.max_evaluations, config.budget.max_wall_s};
  o.seed = seed;
  o.threads = threads;
  return o;
}

void check_grasps(std::span<const Pose> X_OG) {
  if (X_OG.empty()) fail("grasps", "the batch is empty: nothing to refine");
  for (std::size_t i = 0; i < X_OG.size(); ++i) {
    const std::array<double, 16> m = to_row_major(X_OG[i]);
    const std::string problem = rigid_transform_problem(m);
    if (!problem.empty()) fail("grasps", "grasp {}: {}", i, problem);
  }
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One method's iteration for one grasp. Every iteration refine() asks propose() for each
// active grasp's candidate pose, evaluates the classifiers there, and moves the grasp to the
// candidate if accept() says so. A new method is one function returning its Step (plus its
// Method value and name above).
struct Step {
  // propose() reads the classifiers' gradients at the current grasp: refine() computes them
  // (and counts gradient evaluations instead of value evaluations).
  bool uses_gradient = true;
  // A grasp stops once its score P exceeds flow.freeze_above.
  bool can_freeze = true;
  // accept() may keep the current grasp: RefineResult::accepted counts the moves.
  bool can_reject = false;
  // The candidate for grasp X_OG; logits (k) are the classifiers' there, gradients (k) too if
  // uses_gradient (else empty). Draws only from `rng`, the grasp's own stream.
  std::function<Pose(const Pose& X_OG, std::span<const double> logits,
                     std::span<const Tangent> gradients, Rng& rng)>
      propose;
  // Whether the grasp moves from its log score to the candidate's; unset: always.
  std::function<bool(double log_p, double log_p_candidate, Rng& rng)> accept;
};

Tangent noise6(Rng& rng) {
  Tangent xi;
  for (int i = 0; i < 6; ++i) xi[i] = rng.normal();
  return xi;
}

// GraspFlow's Euler-Maruyama step: drift plus sqrt(2 gamma eta) Gaussian noise, translation and
// rotation with their own step sizes.
Step flow_step(Drift drift, const FlowConfig& flow) {
  Step s;
  s.propose = [drift, flow](const Pose& X_OG, std::span<const double> logits,
                            std::span<const Tangent> gradients, Rng& rng) {
    const Tangent v = composite_drift(drift, logits, gradients);
    const Tangent xi = noise6(rng);
    const double nt = std::sqrt(2 * flow.gamma * flow.eta_trans);
    const double nr = std::sqrt(2 * flow.gamma * flow.eta_rot);
    Tangent step;
    step.head<3>() = flow.eta_trans * v.head<3>() + nt * xi.head<3>();
    step.tail<3>() = flow.eta_rot * v.tail<3>() + nr * xi.tail<3>();
    return retract(X_OG, step);
  };
  return s;
}

// Metropolis-Hastings: a uniform proposal in a box of the tangent space, accepted with
// probability min(1, P'/P). Values only; no freezing, so it keeps its whole budget.
Step mh_step(const MhConfig& mh) {
  Step s;
  s.uses_gradient = false;
  s.can_freeze = false;
  s.can_reject = true;
  s.propose = [mh](const Pose& X_OG, std::span<const double>, std::span<const Tangent>, Rng& rng) {
    Tangent xi;
    for (int q = 0; q < 3; ++q) xi[q] = rng.uniform(-mh.translation_step_m, mh.translation_step_m);
    for (int q = 3; q < 6; ++q) xi[q] = rng.uniform(-mh.rotation_step_rad, mh.rotation_step_rad);
    return retract(X_OG, xi);
  };
  s.accept = [](double log_p, double log_p_candidate, Rng& rng) {
    const double u = 1.0 - rng.uniform();  // (0, 1]
    return std::log(u) <= log_p_candidate - log_p;
  };
  return s;
}

// GraspNet's gradient ascent on the KL drift, the translation step clipped to
// max_translation_step_m (the rotation scaled with it). Deterministic.
Step gradient_step(const GradientConfig& gradient) {
  Step s;
  s.propose = [gradient](const Pose& X_OG, std::span<const double> logits,
                         std::span<const Tangent> gradients, Rng&) {
    const Tangent v = composite_drift(Drift::kKl, logits, gradients);
    Tangent step;
    step.head<3>() = gradient.eta_trans * v.head<3>();
    step.tail<3>() = gradient.eta_rot * v.tail<3>();
    const double len = step.head<3>().norm();
    if (len > gradient.max_translation_step_m) step *= gradient.max_translation_step_m / len;
    return retract(X_OG, step);
  };
  return s;
}

Step step_for(const RefineOptions& o) {
  switch (o.method) {
    case Method::kKl:
      return flow_step(Drift::kKl, o.flow);
    case Method::kLogd:
      return flow_step(Drift::kLogd, o.flow);
    case Method::kJs:
      return flow_step(Drift::kJs, o.flow);
    case Method::kMh:
      return mh_step(o.mh);
    case Method::kGradient:
      return gradient_step(o.gradient);
  }
  fail("refine", "unknown method {}", static_cast<int>(o.method));
}

void check_refine_inputs(std::span<const Pose> X_OG, std::span<const ClassifierPtr> classifiers,
                         const RefineOptions& o) {
  check_grasps(X_OG);
  if (classifiers.empty()) fail("refine", "no classifiers");
  for (const auto& c : classifiers)
    if (!c) fail("refine", "null classifier");
  // Named as refine.yaml names them (threads is an option only).
  if (o.iterations < 1) fail("iterations", "must be >= 1, got {}", o.iterations);
  if (o.threads < 1) fail("threads", "must be >= 1, got {}", o.threads);
  if (o.budget.max_evaluations < 0)
    fail("budget.max_evaluations", "must be >= 0, got {}", o.budget.max_evaluations);
  if (!(o.budget.max_wall_s >= 0))
    fail("budget.max_wall_s", "must be >= 0, got {}", o.budget.max_wall_s);
  // Named by their section, as in refine.yaml ("flow.eta_trans").
  const auto validate_section = [](auto& section, const char* prefix) {
    ConfigValidator validator(prefix);
    const_cast<std::remove_cvref_t<decltype(section)>&>(section).visit(validator);
  };
  validate_section(o.flow, "flow.");
  validate_section(o.mh, "mh.");
  validate_section(o.gradient, "gradient.");
}

// The classifiers of a run, evaluated on grasps by id: batched ones in one call from this
// thread, the others in parallel blocks on the run's arena.
class Evaluator {
 public:
  Evaluator(std::span<const ClassifierPtr> classifiers, const Scene& scene, std::size_t n,
            int threads)
      : classifiers_(classifiers), scene_(scene), k_(classifiers.size()), arena_(threads) {
    for (const auto& c : classifiers) {
      states_.push_back(c->make_state(n));
      (c->batched() ? any_batched_ : any_unbatched_) = true;
    }
  }

  // body(begin, end) over [0, count) in parallel blocks.
  template <class Body>
  void parallel(std::size_t count, Body&& body) {
    const std::size_t grain = 16;
    arena_.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(0, count, grain),
          [&](const tbb::blocked_range<std::size_t>& range) { body(range.begin(), range.end()); });
    });
  }

  // Every classifier c on poses[ids[j]]: logits[ids[j] * k + c] (and gradients, unless null).
  void evaluate(const std::vector<Pose>& poses, const std::vector<std::size_t>& ids,
                std::vector<double>& logits, std::vector<Tangent>* gradients) {
    if (any_batched_) evaluate_some(poses, ids, true, logits, gradients);
    if (any_unbatched_)
      parallel(ids.size(), [&](std::size_t b, std::size_t e) {
        evaluate_some(poses, std::span<const std::size_t>(ids).subspan(b, e - b), false, logits,
                      gradients);
      });
  }

 private:
  // The classifiers with batched() == batched.
  void evaluate_some(const std::vector<Pose>& poses, std::span<const std::size_t> ids, bool batched,
                     std::vector<double>& logits, std::vector<Tangent>* gradients) const {
    std::vector<Pose> X(ids.size());
    for (std::size_t j = 0; j < ids.size(); ++j) X[j] = poses[ids[j]];
    std::vector<double> d(ids.size());
    std::vector<Tangent> g(gradients ? ids.size() : 0);
    for (std::size_t c = 0; c < k_; ++c) {
      if (classifiers_[c]->batched() != batched) continue;
      classifiers_[c]->evaluate(X, ids, scene_, states_[c].get(), d, g);
      for (std::size_t j = 0; j < ids.size(); ++j) {
        if (!std::isfinite(d[j]))
          fail("refine", "classifier '{}' gave a non-finite logit for grasp {}",
               classifiers_[c]->name(), ids[j]);
        logits[ids[j] * k_ + c] = d[j];
        if (gradients) (*gradients)[ids[j] * k_ + c] = g[j];
      }
    }
  }

  std::span<const ClassifierPtr> classifiers_;
  const Scene& scene_;
  std::size_t k_;
  std::vector<std::unique_ptr<ClassifierState>> states_;
  bool any_batched_ = false, any_unbatched_ = false;
  tbb::task_arena arena_;
};

// Why the run must stop before iteration t (1-based) with `active` grasps to move; empty: it
// goes on. A time budget stops it when the next iteration, at the mean pace so far, would
// likely overrun (init_s: the time of iteration 0).
std::string stop_before(std::size_t t, std::size_t active, const ComputeUsed& used,
                        const Budget& budget, Clock::time_point start, double init_s) {
  if (active == 0) return "all frozen";
  if (budget.max_evaluations > 0 &&
      used.total_evaluations() + static_cast<std::int64_t>(active) > budget.max_evaluations)
    return "evaluation budget";
  if (budget.max_wall_s > 0) {
    const double elapsed = seconds_since(start);
    const double per_iter = t > 1 ? (elapsed - init_s) / static_cast<double>(t - 1) : init_s;
    if (elapsed + 0.5 * per_iter > budget.max_wall_s) return "time budget";
  }
  return {};
}

// The grasps' state through a run: poses (in the result), the classifiers' logits and gradients
// there and at the candidates, log scores and random streams.
class Refiner {
 public:
  Refiner(std::span<const Pose> X_OG, std::span<const ClassifierPtr> classifiers,
          const Scene& scene, const RefineOptions& o)
      : o_(o),
        step_(step_for(o)),
        n_(X_OG.size()),
        k_(classifiers.size()),
        evaluator_(classifiers, scene, n_, o.threads),
        logits_(n_ * k_),
        candidate_logits_(n_ * k_),
        grads_(step_.uses_gradient ? n_ * k_ : 0),
        candidate_grads_(step_.uses_gradient ? n_ * k_ : 0),
        candidates_(n_),
        log_p_(n_) {
    r_.n = n_;
    r_.k = k_;
    r_.X_OG.assign(X_OG.begin(), X_OG.end());
    r_.accepted.assign(n_, 0);
    r_.frozen.assign(n_, 0);
    rngs_.reserve(n_);
    for (std::size_t i = 0; i < n_; ++i)
      rngs_.emplace_back(o.seed, std::initializer_list<std::uint64_t>{i});
  }

  // Iteration 0: the initial grasps.
  void initial() {
    std::vector<std::size_t> all(n_);
    std::iota(all.begin(), all.end(), 0);
    evaluator_.evaluate(r_.X_OG, all, logits_, step_.uses_gradient ? &grads_ : nullptr);
    columns_.emplace_back(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      log_p_[i] = score_of(logits_, i);
      columns_[0][i] = std::exp(log_p_[i]);
      freeze(i);
    }
    (step_.uses_gradient ? r_.used.gradient_evaluations : r_.used.value_evaluations) +=
        static_cast<std::int64_t>(n_);
    r_.initial_logits = logits_;
  }

  // The grasps not frozen.
  const std::vector<std::size_t>& active() {
    active_.clear();
    for (std::size_t i = 0; i < n_; ++i)
      if (!r_.frozen[i]) active_.push_back(i);
    return active_;
  }

  // One iteration on the active grasps; want_grad: the gradients at the new grasps are needed
  // (for a next step).
  void iterate(bool want_grad) {
    // Candidates, each grasp with its own random stream.
    evaluator_.parallel(active_.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j) {
        const std::size_t i = active_[j];
        const auto g = step_.uses_gradient ? std::span<const Tangent>(grads_.data() + i * k_, k_)
                                           : std::span<const Tangent>();
        candidates_[i] = step_.propose(
            r_.X_OG[i], std::span<const double>(logits_.data() + i * k_, k_), g, rngs_[i]);
      }
    });
    evaluator_.evaluate(candidates_, active_, candidate_logits_,
                        want_grad ? &candidate_grads_ : nullptr);
    // Acceptance and scores.
    evaluator_.parallel(active_.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j) accept_or_keep(active_[j], want_grad);
    });
    columns_.emplace_back(n_);
    for (std::size_t i = 0; i < n_; ++i) columns_.back()[i] = std::exp(log_p_[i]);
    (want_grad ? r_.used.gradient_evaluations : r_.used.value_evaluations) +=
        static_cast<std::int64_t>(active_.size());
  }

  RefineResult& result() { return r_; }
  bool uses_gradient() const { return step_.uses_gradient; }

  // The result after `iterations` iterations: the score columns that were run, the last logits.
  RefineResult finish(int iterations) {
    r_.iterations = iterations;
    const std::size_t cols = static_cast<std::size_t>(iterations) + 1;
    r_.scores.resize(n_ * cols);
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t c = 0; c < cols; ++c) r_.scores[i * cols + c] = columns_[c][i];
    r_.logits = std::move(logits_);
    return std::move(r_);
  }

 private:
  double score_of(const std::vector<double>& l, std::size_t i) const {
    return composite_log_score(std::span<const double>(l.data() + i * k_, k_));
  }
  void freeze(std::size_t i) {
    if (step_.can_freeze && std::exp(log_p_[i]) > o_.flow.freeze_above) r_.frozen[i] = 1;
  }
  // Grasp i moves to its candidate if the step accepts it.
  void accept_or_keep(std::size_t i, bool want_grad) {
    const double lp = score_of(candidate_logits_, i);
    if (!step_.accept || step_.accept(log_p_[i], lp, rngs_[i])) {
      r_.X_OG[i] = candidates_[i];
      log_p_[i] = lp;
      for (std::size_t c = 0; c < k_; ++c) logits_[i * k_ + c] = candidate_logits_[i * k_ + c];
      if (want_grad)
        for (std::size_t c = 0; c < k_; ++c) grads_[i * k_ + c] = candidate_grads_[i * k_ + c];
      if (step_.can_reject) ++r_.accepted[i];
    }
    freeze(i);
  }

  const RefineOptions& o_;
  const Step step_;
  const std::size_t n_, k_;
  Evaluator evaluator_;
  RefineResult r_;
  // One column of scores per iteration run (the requested count may be huge under a budget).
  std::vector<std::vector<double>> columns_;
  std::vector<double> logits_, candidate_logits_;
  std::vector<Tangent> grads_, candidate_grads_;
  std::vector<Pose> candidates_;
  std::vector<double> log_p_;
  std::vector<Rng> rngs_;
  std::vector<std::size_t> active_;
};

}  // namespace

RefineResult refine(std::span<const Pose> X_OG, std::span<const ClassifierPtr> classifiers,
                    const Scene& scene, const RefineOptions& o) {
  check_refine_inputs(X_OG, classifiers, o);
  const auto start = Clock::now();
  Refiner refiner(X_OG, classifiers, scene, o);
  refiner.initial();
  RefineResult& r = refiner.result();
  r.stop_reason = "iterations";
  const double init_s = seconds_since(start);
  const auto T = static_cast<std::size_t>(o.iterations);
  std::size_t t = 1;
  for (; t <= T; ++t) {
    const std::size_t active = refiner.active().size();
    if (std::string stop = stop_before(t, active, r.used, o.budget, start, init_s); !stop.empty()) {
      r.stop_reason = std::move(stop);
      break;
    }
    // A flow needs the gradient at its new state for the next step only.
    refiner.iterate(refiner.uses_gradient() && t < T);
  }
  RefineResult out = refiner.finish(static_cast<int>(t - 1));
  out.used.wall_s = seconds_since(start);
  return out;
}

std::vector<ClassifierPtr> make_classifiers(const std::vector<std::string>& names,
                                            const RefineConfig& config,
                                            const objects::ObjectModel* object,
                                            std::optional<Vec3> handover_point_O) {
  if (names.empty()) fail("classifiers", "no classifier named (known: execution, handover)");
  std::vector<ClassifierPtr> out;
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (!seen.insert(name).second) fail("classifiers", "'{}' is named twice", name);
    if (name == "execution") {
      out.push_back(std::make_shared<ExecutionClassifier>(config.execution));
    } else if (name == "handover") {
      Vec3 c;
      if (handover_point_O)
        c = *handover_point_O;
      else if (object)
        c = handover_centroid(*object, config.handover);
      else
        fail("classifiers", "the handover classifier needs an object (or a handover point)");
      out.push_back(std::make_shared<HandoverClassifier>(config.handover, c));
    } else {
      fail("classifiers", "unknown classifier '{}' (known: execution, handover)", name);
    }
  }
  return out;
}

}  // namespace graspflow::refine
