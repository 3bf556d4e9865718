// graspflow-bench-refine: throughput of refinement with the execution and handover classifiers,
// and the cost of the kinematics underneath (one IK sweep, one Jacobian).
//
//   graspflow-bench-refine [--grasps N] [--iterations T] [--seed S]
//
// Prints grasp-iterations per second (one grasp-iteration = one update and one value+gradient
// evaluation of both classifiers) for the KL flow on 1 and 2 threads, per wall second and per
// CPU second (the machine may be shared), with and without the
// execution classifier's warm start, and per-call costs of the kinematics.
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <string>
#include <thread>

#include "graspflow/core/rng.h"
#include "graspflow/refine/execution.h"
#include "graspflow/refine/handover.h"
#include "graspflow/refine/panda.h"
#include "graspflow/refine/refine.h"

using namespace graspflow;
using namespace graspflow::refine;
using Clock = std::chrono::steady_clock;

namespace {

volatile double g_sink = 0;

std::vector<Pose> random_grasps(std::size_t n, std::uint64_t seed) {
  std::vector<Pose> X;
  for (std::size_t i = 0; i < n; ++i) {
    Rng rng(seed, {i});
    Pose g = Pose::Identity();
    g.linear() = rng.rotation().toRotationMatrix();
    g.translation() = Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
    X.push_back(g);
  }
  return X;
}

// CPU seconds per call (process CPU time: robust on a shared machine; single-threaded here).
template <class F>
double seconds_per_call(F&& f, int calls) {
  const std::clock_t c0 = std::clock();
  for (int i = 0; i < calls; ++i) f(i);
  return static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC / calls;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 2000;
  int iterations = 50;
  std::uint64_t seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--grasps")
      n = std::stoul(argv[i + 1]);
    else if (a == "--iterations")
      iterations = std::stoi(argv[i + 1]);
    else if (a == "--seed")
      seed = std::stoull(argv[i + 1]);
    else {
      fmt::print(stderr,
                 "usage: graspflow-bench-refine [--grasps N] [--iterations T] [--seed S]\n");
      return 2;
    }
  }
  const std::vector<Pose> X = random_grasps(n, seed);
  RefineConfig cfg;
  Scene scene;
  scene.X_OB = base_in_object(cfg.execution);
  fmt::print(
      "graspflow-bench-refine: {} grasps, {} iterations, object at (0.5, 0, 0.1) m in the "
      "base frame, hardware threads {}\n",
      n, iterations, std::thread::hardware_concurrency());

  // Kinematics.
  const ExecutionClassifier exec(cfg.execution);
  std::vector<Pose> X_BF;
  for (const Pose& g : X) X_BF.push_back(ExecutionClassifier::flange_pose(g, scene));
  const int m = static_cast<int>(std::min<std::size_t>(n, 500));
  const double ik_sweep = seconds_per_call(
      [&](int i) {
        for (int j = 0; j < 100; ++j)
          g_sink = g_sink + panda::inverse_kinematics(X_BF[static_cast<std::size_t>(i)],
                                                      -2.6973 + j * 5.3946 / 99)
                                .reach_excess_m;
      },
      m);
  const double full_solve = seconds_per_call(
      [&](int i) { g_sink = g_sink + exec.solve(X_BF[static_cast<std::size_t>(i)]).w; }, m);
  Rng rng(seed, {999});
  std::vector<panda::Joints> qs(1000);
  for (auto& q : qs)
    for (int j = 0; j < 7; ++j)
      q[j] = rng.uniform(panda::kJointMin[static_cast<std::size_t>(j)],
                         panda::kJointMax[static_cast<std::size_t>(j)]);
  const double jac = seconds_per_call(
      [&](int i) {
        g_sink = g_sink + panda::jacobian(qs[static_cast<std::size_t>(i % 1000)])(0, 0);
      },
      200000);
  const double manip = seconds_per_call(
      [&](int i) {
        g_sink = g_sink + panda::manipulability(qs[static_cast<std::size_t>(i % 1000)]);
      },
      200000);
  const double manip_grad = seconds_per_call(
      [&](int i) {
        panda::Joints g;
        g_sink = g_sink + panda::manipulability(qs[static_cast<std::size_t>(i % 1000)], &g);
      },
      200000);
  fmt::print("one IK sweep (100 q7 values x 8 branches, IK only):     {:8.2f} us CPU\n",
             ik_sweep * 1e6);
  fmt::print("one cold execution solve (sweep + w + q7 refinement):  {:8.2f} us CPU\n",
             full_solve * 1e6);
  fmt::print("one Jacobian (FK chain + 6x7 geometric Jacobian):       {:8.3f} us CPU\n", jac * 1e6);
  fmt::print("one manipulability sqrt(det(J J^T)):                    {:8.3f} us CPU\n",
             manip * 1e6);
  fmt::print("one manipulability with its analytic joint gradient:    {:8.3f} us CPU\n",
             manip_grad * 1e6);

  // Refinement throughput.
  const auto handover = std::make_shared<HandoverClassifier>(cfg.handover, Vec3(0.05, 0, 0));
  for (bool warm : {true, false}) {
    ExecutionConfig ec = cfg.execution;
    ec.warm_start = warm;
    const std::vector<ClassifierPtr> cs{std::make_shared<ExecutionClassifier>(ec), handover};
    for (int threads : {1, 2}) {
      RefineOptions o = options_from_config(cfg, seed, threads);
      o.iterations = warm ? iterations : std::max(2, iterations / 10);
      const std::clock_t c0 = std::clock();
      const RefineResult r = graspflow::refine::refine(X, cs, scene, o);
      const double cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      const double gi = static_cast<double>(r.n) * r.iterations;
      fmt::print(
          "KL flow, execution+handover, warm start {:3}, {} thread{}: {:9.0f} grasp-iterations/s "
          "wall, {:7.0f} per CPU-second ({} x {} grasp-iterations, {:.3f} s wall, {:.3f} s CPU, "
          "initial cold sweep included)\n",
          warm ? "on" : "off", threads, threads > 1 ? "s" : " ", gi / r.used.wall_s, gi / cpu_s,
          r.n, r.iterations, r.used.wall_s, cpu_s);
    }
  }
  return g_sink == 12345.678 ? 1 : 0;
}
