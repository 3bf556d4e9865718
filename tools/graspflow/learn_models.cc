// The learned models in graspflow sample --sampler vae and graspflow refine --classifiers
// stability: the bodies, which run LibTorch (graspflow-learn only; the options are in
// cmd_sample.cc and cmd_refine.cc).
#include <cstdio>
#include <memory>

#include "graspflow/bench/grasp_file.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/learn/models.h"
#include "graspflow/learn/train.h"
#include "graspflow/render/observation.h"
#include "learn_commands.h"

namespace graspflow::cli {

// The VAE on the object's observed cloud (rendered as in training).
void run_vae_sample(const SampleOptions& options) {
  if (options.model.empty()) fail("--sampler vae", "needs --model VAE.pt (graspflow train vae)");
  { AtomicOutput check(options.out_file); }
  const learn::VaeModel vae = learn::VaeModel::load(options.model);
  const objects::ObjectModel object = load_one_object(options.objects, options.object_name);
  learn::CloudConfig clouds;
  clouds.observation.points = vae.num_points();
  const std::vector<Vec3> cloud = learn::observe_cloud(object, clouds, 0);
  bench::GraspFile file;
  file.X_OG = vae.sample(cloud, static_cast<std::size_t>(options.count),
                         static_cast<std::uint64_t>(options.seed));
  file.object = object.name;
  file.sampler = "vae";
  file.seed = static_cast<std::uint64_t>(options.seed);
  file.config_yaml = "model: " + options.model + "\n" + vae.provenance();
  file.cloud_from = "observation";
  bench::write_grasp_file(options.out_file, file);
  std::printf("sampled %zu grasps on %s with the VAE %s; written to %s\n", file.X_OG.size(),
              object.name.c_str(), options.model.c_str(), options.out_file.c_str());
}

LearnedStability load_stability_classifier(const std::string& model_file,
                                           const std::string& cloud_file,
                                           const objects::ObjectModel* object) {
  auto model =
      std::make_shared<const learn::StabilityModel>(learn::StabilityModel::load(model_file));
  LearnedStability out;
  if (!cloud_file.empty()) {
    out.cloud = render::read_observation(cloud_file).points;
  } else {
    if (!object)
      fail("--classifiers",
           "'stability' needs --cloud C.h5 or an object (--objects DIR --object NAME "
           "or --mesh FILE)");
    learn::CloudConfig clouds;
    clouds.observation.points = model->num_points();
    out.cloud = learn::observe_cloud(*object, clouds, 0);
  }
  out.classifier = std::make_shared<learn::StabilityClassifier>(model);
  return out;
}

}  // namespace graspflow::cli
