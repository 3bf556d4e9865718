// graspflow config NAME: prints a config's built-in defaults as YAML, the starting point for a
// config file (configs/NAME.yaml holds the same values; label-acronym, a preset, is the label
// defaults with FleX's robust labels, and its file lists only what differs).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "graspflow/bench/antipodal_sampler.h"
#include "graspflow/bench/benchmark.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/refine/config.h"
#include "graspflow/render/observation.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::cli {

const std::map<std::string, std::function<std::string()>>& default_configs() {
  static const std::map<std::string, std::function<std::string()>> configs{
      {"bench", [] { return config_to_yaml(bench::BenchConfig{}); }},
      {"label", [] { return config_to_yaml(sim::LabelConfig{}); }},
      // The preset of `label --acronym` (configs/label-acronym.yaml): FleX's robust labels.
      {"label-acronym", [] { return config_to_yaml(sim::acronym_label_config()); }},
      {"objects", [] { return config_to_yaml(objects::ObjectSetConfig{}); }},
      {"refine", [] { return config_to_yaml(refine::RefineConfig{}); }},
      {"observation", [] { return config_to_yaml(render::ObservationConfig{}); }},
      {"sampler", [] { return config_to_yaml(bench::AntipodalConfig{}); }},
      {"train", [] { return config_to_yaml(learn::TrainConfig{}); }},
  };
  return configs;
}

void add_config_command(CLI::App& app) {
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("config", "Print a config's defaults as YAML");
  std::vector<std::string> names;
  for (const auto& [key, _] : default_configs()) names.push_back(key);
  cmd->add_option("name", *name, fmt::format("One of: {}", fmt::join(names, ", ")))->required();
  cmd->callback([name, names] {
    run_guarded("config", [&] {
      const auto it = default_configs().find(*name);
      if (it == default_configs().end()) throw Error(not_one_of(*name, "config", names));
      std::fputs(it->second().c_str(), stdout);
    });
  });
}

}  // namespace graspflow::cli
