#include "graspflow/refine/refine.h"

#include <fmt/ranges.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <numeric>
#include <set>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/handover.h"

namespace graspflow::refine {

Method parse_method(std::string_view name) {
  if (name == "kl") return Method::kl;
  if (name == "logd") return Method::logd;
  if (name == "js") return Method::js;
  if (name == "mh") return Method::mh;
  if (name == "gradient") return Method::gradient;
  fail("method", "unknown method '{}' (known: kl, logd, js, mh, gradient)", name);
}

std::string method_name(Method method) {
  switch (method) {
    case Method::kl:
      return "kl";
    case Method::logd:
      return "logd";
    case Method::js:
      return "js";
    case Method::mh:
      return "mh";
    case Method::gradient:
      return "gradient";
  }
  return "?";
}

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

// Per-run working set.
struct Run {
  std::span<const ClassifierPtr> classifiers;
  const Observation& obs;
  std::vector<std::unique_ptr<ClassifierState>> states;
  std::size_t k;

  // Evaluates the classifiers c with classifiers[c]->batched() == batched on poses[ids[j]],
  // writing logits[ids[j] * k + c] (and gradients).
  void evaluate(const std::vector<Pose>& poses, std::span<const std::size_t> ids, bool batched,
                std::vector<double>& logits, std::vector<Tangent>* gradients) const {
    std::vector<Pose> X(ids.size());
    for (std::size_t j = 0; j < ids.size(); ++j) X[j] = poses[ids[j]];
    std::vector<double> d(ids.size());
    std::vector<Tangent> g(gradients ? ids.size() : 0);
    for (std::size_t c = 0; c < k; ++c) {
      if (classifiers[c]->batched() != batched) continue;
      classifiers[c]->evaluate(X, ids, obs, states[c].get(), d, g);
      for (std::size_t j = 0; j < ids.size(); ++j) {
        if (!std::isfinite(d[j]))
          fail("refine", "classifier '{}' gave a non-finite logit for grasp {}",
               classifiers[c]->name(), ids[j]);
        logits[ids[j] * k + c] = d[j];
        if (gradients) (*gradients)[ids[j] * k + c] = g[j];
      }
    }
  }
};

Tangent noise6(Rng& rng) {
  Tangent xi;
  for (int i = 0; i < 6; ++i) xi[i] = rng.normal();
  return xi;
}

}  // namespace

RefineResult refine(std::span<const Pose> X_OG, std::span<const ClassifierPtr> classifiers,
                    const Observation& obs, const RefineOptions& o) {
  check_grasps(X_OG);
  if (classifiers.empty()) fail("refine", "no classifiers");
  for (const auto& c : classifiers)
    if (!c) fail("refine", "null classifier");
  if (o.iterations < 1) fail("refine", "iterations must be >= 1, got {}", o.iterations);
  if (o.threads < 1) fail("refine", "threads must be >= 1, got {}", o.threads);
  if (o.budget.max_evaluations < 0 || !(o.budget.max_wall_s >= 0))
    fail("refine", "budgets must be non-negative");
  validate_config(o.flow);
  validate_config(o.mh);
  validate_config(o.gradient);

  const auto start = Clock::now();
  const std::size_t n = X_OG.size(), k = classifiers.size();
  const bool flow = o.method == Method::kl || o.method == Method::logd || o.method == Method::js;
  const bool uses_gradient = o.method != Method::mh;
  const Drift drift = o.method == Method::logd ? Drift::logd
                      : o.method == Method::js ? Drift::js
                                               : Drift::kl;
  const bool can_freeze = o.method != Method::mh;

  Run run{classifiers, obs, {}, k};
  for (const auto& c : classifiers) run.states.push_back(c->make_state(n));

  RefineResult r;
  r.n = n;
  r.k = k;
  r.X_OG.assign(X_OG.begin(), X_OG.end());
  r.accepted.assign(n, 0);
  r.frozen.assign(n, 0);
  const auto T = static_cast<std::size_t>(o.iterations);
  // One column of scores per iteration run (the requested count may be huge under a budget).
  std::vector<std::vector<double>> columns(1, std::vector<double>(n));
  std::vector<double> logits(n * k), proposal_logits(o.method == Method::mh ? n * k : 0);
  std::vector<Tangent> grads(uses_gradient ? n * k : 0);
  std::vector<Pose> proposals(o.method == Method::mh ? n : 0);
  std::vector<double> log_p(n);
  std::vector<Rng> rngs;
  rngs.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    rngs.emplace_back(o.seed, std::initializer_list<std::uint64_t>{i});

  tbb::task_arena arena(o.threads);
  const std::size_t grain = 16;
  // body(begin, end) over [0, count) in parallel blocks.
  auto parallel = [&](std::size_t count, auto&& body) {
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(0, count, grain),
          [&](const tbb::blocked_range<std::size_t>& range) { body(range.begin(), range.end()); });
    });
  };
  bool any_batched = false, any_unbatched = false;
  for (const auto& c : classifiers) (c->batched() ? any_batched : any_unbatched) = true;
  // Every classifier on poses[ids]: batched ones in one call, the others in parallel blocks.
  auto evaluate = [&](const std::vector<Pose>& poses, const std::vector<std::size_t>& ids,
                      std::vector<double>& l, std::vector<Tangent>* g) {
    if (any_batched) run.evaluate(poses, ids, true, l, g);
    if (any_unbatched)
      parallel(ids.size(), [&](std::size_t b, std::size_t e) {
        run.evaluate(poses, std::span<const std::size_t>(ids).subspan(b, e - b), false, l, g);
      });
  };
  auto score_of = [&](const std::vector<double>& l, std::size_t i) {
    return composite_log_score(std::span<const double>(l.data() + i * k, k));
  };

  // Iteration 0: the initial grasps.
  {
    std::vector<std::size_t> all(n);
    std::iota(all.begin(), all.end(), 0);
    evaluate(r.X_OG, all, logits, uses_gradient ? &grads : nullptr);
    for (std::size_t i = 0; i < n; ++i) {
      log_p[i] = score_of(logits, i);
      columns[0][i] = std::exp(log_p[i]);
      if (can_freeze && std::exp(log_p[i]) > o.flow.freeze_above) r.frozen[i] = 1;
    }
  }
  (uses_gradient ? r.used.gradient_evaluations : r.used.value_evaluations) +=
      static_cast<std::int64_t>(n);

  r.initial_logits = logits;
  r.stop_reason = "iterations";
  const double init_s = std::chrono::duration<double>(Clock::now() - start).count();
  std::size_t t = 1;
  std::vector<std::size_t> active;
  for (; t <= T; ++t) {
    active.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (!r.frozen[i]) active.push_back(i);
    if (active.empty()) {
      r.stop_reason = "all frozen";
      break;
    }
    if (o.budget.max_evaluations > 0 &&
        r.used.total_evaluations() + static_cast<std::int64_t>(active.size()) >
            o.budget.max_evaluations) {
      r.stop_reason = "evaluation budget";
      break;
    }
    if (o.budget.max_wall_s > 0) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const double per_iter = t > 1 ? (elapsed - init_s) / static_cast<double>(t - 1) : init_s;
      if (elapsed + 0.5 * per_iter > o.budget.max_wall_s) {
        r.stop_reason = "time budget";
        break;
      }
    }
    // A flow needs the gradient at its new state for the next step only.
    const bool want_grad = uses_gradient && t < T;
    columns.emplace_back(n);
    std::vector<double>& column = columns.back();
    // Moves (MH: proposals), each grasp with its own random stream.
    parallel(active.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j) {
        const std::size_t i = active[j];
        if (o.method == Method::mh) {
          Tangent xi;
          for (int q = 0; q < 3; ++q)
            xi[q] = rngs[i].uniform(-o.mh.translation_step_m, o.mh.translation_step_m);
          for (int q = 3; q < 6; ++q)
            xi[q] = rngs[i].uniform(-o.mh.rotation_step_rad, o.mh.rotation_step_rad);
          proposals[i] = retract(r.X_OG[i], xi);
          continue;
        }
        const Tangent v = composite_drift(drift, std::span<const double>(logits.data() + i * k, k),
                                          std::span<const Tangent>(grads.data() + i * k, k));
        Tangent step;
        if (flow) {
          const Tangent xi = noise6(rngs[i]);
          const double nt = std::sqrt(2 * o.flow.gamma * o.flow.eta_trans);
          const double nr = std::sqrt(2 * o.flow.gamma * o.flow.eta_rot);
          step.head<3>() = o.flow.eta_trans * v.head<3>() + nt * xi.head<3>();
          step.tail<3>() = o.flow.eta_rot * v.tail<3>() + nr * xi.tail<3>();
        } else {
          step.head<3>() = o.gradient.eta_trans * v.head<3>();
          step.tail<3>() = o.gradient.eta_rot * v.tail<3>();
          const double len = step.head<3>().norm();
          if (len > o.gradient.max_translation_step_m)
            step *= o.gradient.max_translation_step_m / len;
        }
        r.X_OG[i] = retract(r.X_OG[i], step);
      }
    });
    if (o.method == Method::mh)
      evaluate(proposals, active, proposal_logits, nullptr);
    else
      evaluate(r.X_OG, active, logits, want_grad ? &grads : nullptr);
    // Acceptance (MH) and scores.
    parallel(active.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j) {
        const std::size_t i = active[j];
        if (o.method == Method::mh) {
          const double lp = score_of(proposal_logits, i);
          const double u = 1.0 - rngs[i].uniform();  // (0, 1]
          if (std::log(u) <= lp - log_p[i]) {        // accept with probability min(1, P'/P)
            r.X_OG[i] = proposals[i];
            log_p[i] = lp;
            for (std::size_t c = 0; c < k; ++c) logits[i * k + c] = proposal_logits[i * k + c];
            ++r.accepted[i];
          }
        } else {
          log_p[i] = score_of(logits, i);
        }
        if (can_freeze && std::exp(log_p[i]) > o.flow.freeze_above) r.frozen[i] = 1;
      }
    });
    for (std::size_t i = 0; i < n; ++i) column[i] = std::exp(log_p[i]);
    (want_grad ? r.used.gradient_evaluations : r.used.value_evaluations) +=
        static_cast<std::int64_t>(active.size());
  }
  r.iterations = static_cast<int>(t - 1);
  // Keep the columns that were run.
  const std::size_t cols = t;
  r.scores.resize(n * cols);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 0; c < cols; ++c) r.scores[i * cols + c] = columns[c][i];
  r.logits = std::move(logits);
  r.used.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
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
